// Catch2 main for liquepipe's C++ tests: PETSc/MPI initialised around the run.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>
#include <dolfinx/common/log.h>
#include <petscsys.h>

int main(int argc, char* argv[])
{
  int fake_argc = 1;
  dolfinx::init_logging(fake_argc, argv); // dolfinx messages: warnings only
  PetscInitialize(&fake_argc, &argv, nullptr, nullptr);
  int result;
  {
    result = Catch::Session().run(argc, argv);
  }
  PetscFinalize();
  return result;
}
