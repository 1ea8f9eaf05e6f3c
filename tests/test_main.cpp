// Catch2 main for liquepipe's C++ tests: PETSc/MPI initialised around the run.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>
#include <dolfinx/common/log.h>
#include <petscsys.h>

#include <common/Reproducibility.h>

int main(int argc, char* argv[])
{
  int fake_argc = 1;
  dolfinx::init_logging(fake_argc, argv); // dolfinx messages: warnings only
  liquepipe::pin_library_threads(); // as the liquepipe binary does
  if (PetscInitialize(&fake_argc, &argv, nullptr, nullptr) != 0)
    return 1;
  int result;
  {
    result = Catch::Session().run(argc, argv);
  }
  if (PetscFinalize() != 0)
    return 1;
  return result;
}
