// liquepipe — short names for the dolfinx finite-element types, for the
// solvers' sources. Include it in .cpp files only: a header must not inject
// names into the files that include it.
#pragma once

#include "common/dolfinx_fwd.h"

namespace liquepipe
{
using dolfinx::fem::Constant;
using dolfinx::fem::Function;
using dolfinx::fem::FunctionSpace;
/// The scalar type of every form, vector and matrix (PETSc is built real,
/// double precision).
using T = double;
} // namespace liquepipe
