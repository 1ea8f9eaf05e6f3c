// liquepipe — every PETSc call checked: a failing call throws, naming it.
#pragma once

#include <petscsys.h>
#include <source_location>

namespace liquepipe
{

/// @brief Throw std::runtime_error when a PETSc call returned an error
/// code, naming the call, the code, PETSc's own description of it (as
/// dolfinx's la::petsc::error does) and the calling file and line.
/// @param[in] ierr the call's return value
/// @param[in] call the PETSc function's name, e.g. "KSPSolve"
void petsc_check(PetscErrorCode ierr, const char* call,
                 std::source_location where = std::source_location::current());

/// @brief For destructors, which must not throw: report a failed PETSc call
/// on stderr instead (the object is being destroyed either way).
void petsc_check_noexcept(PetscErrorCode ierr, const char* call,
                          std::source_location where = std::source_location::current()) noexcept;

} // namespace liquepipe
