// liquepipe — forward declarations of the dolfinx types our public headers
// name, so that those headers need not pull in dolfinx.
#pragma once

#include <cstdint>

namespace dolfinx::fem
{
template <typename T>
class Function;
template <typename T>
class Form;
template <typename T>
class Constant;
template <typename T>
class Expression;
template <typename T>
class DirichletBC;
class FunctionSpace;
enum class IntegralType : std::int8_t;
} // namespace dolfinx::fem
namespace dolfinx::mesh
{
class Mesh;
template <typename T>
class MeshTags;
} // namespace dolfinx::mesh
namespace dolfinx::la::petsc
{
class Matrix;
}
