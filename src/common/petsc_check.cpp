#include "common/petsc_check.h"

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace liquepipe
{

void petsc_check(PetscErrorCode ierr, const char* call, std::source_location where)
{
  if (ierr == 0)
    return;
  // The same message as dolfinx's la::petsc::error, plus where it was called.
  const char* description = nullptr;
  PetscErrorMessage(ierr, &description, nullptr);
  throw std::runtime_error(
      "PETSc call " + std::string(call) + " failed with error code "
      + std::to_string(ierr) + " (" + (description ? description : "no description")
      + ") at " + std::filesystem::path(where.file_name()).filename().string() + ":"
      + std::to_string(where.line()));
}

void petsc_check_noexcept(PetscErrorCode ierr, const char* call,
                          std::source_location where) noexcept
{
  try
  {
    petsc_check(ierr, call, where);
  }
  catch (const std::exception& e)
  {
    std::fprintf(stderr, "liquepipe: warning: %s\n", e.what());
  }
}

} // namespace liquepipe
