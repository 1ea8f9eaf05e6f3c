// liquepipe — Newtonian Stokes flow around a sphere in a spherical container.
#include "flow/SphereStokes.h"

#include "common/fem_names.h"
#include "common/petsc_check.h"

#include <stokes3d.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>
#include <span>

#include <dolfinx/fem/Constant.h>
#include <dolfinx/fem/DirichletBC.h>
#include <dolfinx/fem/Form.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/fem/assembler.h>
#include <dolfinx/fem/petsc.h>
#include <dolfinx/fem/utils.h>
#include <dolfinx/la/petsc.h>
#include <dolfinx/mesh/Mesh.h>
#include <dolfinx/mesh/MeshTags.h>
#include <petscksp.h>

namespace liquepipe
{
using meshing::SphereShellTag;

SphereStokes::SphereStokes(const meshing::SphereShellDomain& domain, double viscosity,
                           const LinearSolverParameters& linear)
    : _domain(domain), _linear(linear)
{
  auto mesh = _domain.mesh;
  if (mesh->geometry().cmap().degree() != 2 or mesh->topology().dim() != 3)
    throw std::invalid_argument("SphereStokes needs curved (order 2) tetrahedra");
  _W = std::make_shared<FunctionSpace>(
      dolfinx::fem::create_functionspace(functionspace_form_stokes3d_reaction, "w", mesh));
  _w = std::make_shared<Function<T>>(_W);
  _rigid_mode = std::make_shared<Function<T>>(_W);
  const std::map<std::string, std::shared_ptr<const Constant<T>>> constants
      = {{"viscosity", std::make_shared<Constant<T>>(viscosity)},
         {"body_force", std::make_shared<Constant<T>>(std::vector<T>{0, 0, 0})},
         {"direction", std::make_shared<Constant<T>>(std::vector<T>{1, 0, 0})}};
  const std::map<std::string, std::shared_ptr<const Function<T>>> coefficients
      = {{"w", _w}, {"rigid_mode", _rigid_mode}};
  const std::map<dolfinx::fem::IntegralType, const dolfinx::mesh::MeshTags<int>*> subdomains
      = {{dolfinx::fem::IntegralType::exterior_facet, _domain.facet_tags.get()}};
  auto form = [&](ufcx_form* f, std::vector<std::shared_ptr<const FunctionSpace>> spaces)
  {
    return std::make_shared<const dolfinx::fem::Form<T>>(
        dolfinx::fem::create_form<T>(*f, spaces, coefficients, constants, subdomains, mesh));
  };
  _a = form(form_stokes3d_a, {_W, _W});
  _L = form(form_stokes3d_L, {_W});
  _a_precond = form(form_stokes3d_a_precond, {_W, _W});
  _reaction = form(form_stokes3d_reaction, {});
  _traction = form(form_stokes3d_traction, {});
}

SphereStokes::~SphereStokes() = default;

/// No slip: (U, 0, 0) on the sphere, 0 on the container, component by
/// component (a constant on each); the pressure fixed at the container dof
/// of smallest global index. Also the unit x velocity on the sphere that
/// makes the rigid mode of the reaction.
void SphereStokes::create_bcs(double speed)
{
  _bcs.clear();
  const auto& tags = *_domain.facet_tags;
  auto inner = tags.find(SphereShellTag::inner_sphere);
  auto outer = tags.find(SphereShellTag::outer_sphere);
  auto on = [&](std::shared_ptr<const FunctionSpace> V, const std::vector<std::int32_t>& f)
  { return dolfinx::fem::locate_dofs_topological(*V, 2, std::span<const std::int32_t>(f)); };
  auto fixed = [&](std::shared_ptr<const FunctionSpace> V, std::vector<std::int32_t> dofs,
                   double value)
  {
    return std::make_shared<const dolfinx::fem::DirichletBC<T>>(
        std::make_shared<const Constant<T>>(value), std::move(dofs), V);
  };
  for (int i = 0; i < 3; ++i)
  {
    auto Vi = _W->sub({0})->sub({i});
    _bcs.push_back(fixed(Vi, on(Vi, inner), i == 0 ? speed : 0.0));
    _bcs.push_back(fixed(Vi, on(Vi, outer), 0.0));
    if (i == 0)
      _unit_x = fixed(Vi, on(Vi, inner), 1.0);
  }

  if (_linear.method == LinearMethod::iterative)
    return; // the Krylov method removes the constant pressure (SaddlePointSolver)
  auto Q = _W->sub({1});
  std::vector<std::int32_t> pin = smallest_global_dof(*Q, on(Q, outer));
  _bcs.push_back(fixed(Q, std::move(pin), 0.0));
}

namespace
{
/// Assemble a bilinear form with identity rows and columns at the
/// Dirichlet dofs (the lifting keeps the operator symmetric).
std::unique_ptr<dolfinx::la::petsc::Matrix>
assemble_operator(const dolfinx::fem::Form<T>& a,
                  const std::vector<std::shared_ptr<const dolfinx::fem::DirichletBC<T>>>& bcs)
{
  auto A = std::make_unique<dolfinx::la::petsc::Matrix>(dolfinx::fem::petsc::create_matrix(a),
                                                        false);
  dolfinx::fem::assemble_matrix(dolfinx::la::petsc::Matrix::set_block_fn(A->mat(), ADD_VALUES),
                                a, bcs);
  petsc_check(MatAssemblyBegin(A->mat(), MAT_FLUSH_ASSEMBLY), "MatAssemblyBegin");
  petsc_check(MatAssemblyEnd(A->mat(), MAT_FLUSH_ASSEMBLY), "MatAssemblyEnd");
  dolfinx::fem::set_diagonal<T>(dolfinx::la::petsc::Matrix::set_fn(A->mat(), INSERT_VALUES),
                                *a.function_spaces().at(0), bcs);
  petsc_check(MatAssemblyBegin(A->mat(), MAT_FINAL_ASSEMBLY), "MatAssemblyBegin");
  petsc_check(MatAssemblyEnd(A->mat(), MAT_FINAL_ASSEMBLY), "MatAssemblyEnd");
  // A symmetric form with the Dirichlet rows and columns both eliminated.
  petsc_check(MatSetOption(A->mat(), MAT_SYMMETRIC, PETSC_TRUE), "MatSetOption");
  return A;
}
} // namespace

SphereDrag SphereStokes::solve(double speed)
{
  create_bcs(speed);
  auto A = assemble_operator(*_a, _bcs);
  std::unique_ptr<dolfinx::la::petsc::Matrix> P;
  if (_linear.method == LinearMethod::iterative)
    P = assemble_operator(*_a_precond, _bcs);

  Function<T> rhs(_W);
  std::span<T> b = rhs.x()->mutable_array();
  dolfinx::fem::assemble_vector<T>(b, *_L);
  dolfinx::fem::apply_lifting<T>(b, {_a}, {_bcs}, {}, 1.0);
  rhs.x()->scatter_rev(std::plus<T>());
  dolfinx::fem::set_bc<T>(b, _bcs);

  Vec bv = dolfinx::la::petsc::create_vector_wrap(*rhs.x());
  Vec xv = dolfinx::la::petsc::create_vector_wrap(*_w->x());
  SaddlePointSolver solver(*_W, _linear, "sphere_stokes_", true);
  solver.set_operators(A->mat(), P ? P->mat() : nullptr, true);
  int iterations = 0;
  try
  {
    iterations = solver.solve(bv, xv);
  }
  catch (...)
  {
    VecDestroy(&bv);
    VecDestroy(&xv);
    throw;
  }
  VecDestroy(&bv);
  VecDestroy(&xv);
  _w->x()->scatter_fwd();

  // Rigid mode: e_x at the sphere's velocity dofs (ghosts included).
  std::fill(_rigid_mode->x()->mutable_array().begin(), _rigid_mode->x()->mutable_array().end(), 0.0);
  _unit_x->set(_rigid_mode->x()->mutable_array());
  auto total = [&](const dolfinx::fem::Form<T>& M)
  {
    T local = dolfinx::fem::assemble_scalar(M), sum = 0;
    MPI_Allreduce(&local, &sum, 1, MPI_DOUBLE, MPI_SUM, _domain.mesh->comm());
    return sum;
  };
  const auto imap = _W->dofmap()->index_map;
  // The traction form gives F_x (the fluid's force on the sphere): drag = -F_x.
  return {total(*_reaction), -total(*_traction),
          imap->size_global() * _W->dofmap()->index_map_bs(), iterations};
}

double sphere_shell_drag(double viscosity, double speed, double a, double b)
{
  const double l = a / b;
  const double K = (1 - std::pow(l, 5))
                   / (1 - 2.25 * l + 2.5 * std::pow(l, 3) - 2.25 * std::pow(l, 5) + std::pow(l, 6));
  return 6 * std::numbers::pi * viscosity * a * speed * K;
}

} // namespace liquepipe
