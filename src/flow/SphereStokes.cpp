// liquepipe — Newtonian Stokes flow around a sphere in a spherical container.
#include "flow/SphereStokes.h"

#include "common/fem_names.h"
#include "common/petsc_check.h"

#include <stokes3d.h>

#include <algorithm>
#include <cmath>
#include <functional>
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

SphereStokes::SphereStokes(const meshing::SphereShellDomain& domain, double viscosity)
    : _domain(domain)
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

  auto Q = _W->sub({1});
  auto pressure = on(Q, outer);
  auto imap = Q->dofmap()->index_map;
  const int bs = Q->dofmap()->index_map_bs();
  std::vector<std::int32_t> blocks(pressure.size());
  std::transform(pressure.begin(), pressure.end(), blocks.begin(), [bs](auto d) { return d / bs; });
  std::vector<std::int64_t> global(blocks.size());
  imap->local_to_global(blocks, global);
  std::int64_t best = std::numeric_limits<std::int64_t>::max(), best_all = 0;
  for (std::size_t k = 0; k < blocks.size(); ++k)
    if (blocks[k] < imap->size_local())
      best = std::min(best, global[k]);
  MPI_Allreduce(&best, &best_all, 1, MPI_INT64_T, MPI_MIN, _domain.mesh->comm());
  std::vector<std::int32_t> pin;
  for (std::size_t k = 0; k < blocks.size(); ++k)
    if (global[k] == best_all)
      pin.push_back(pressure[k]);
  _bcs.push_back(fixed(Q, std::move(pin), 0.0));
}

SphereDrag SphereStokes::solve(double speed)
{
  create_bcs(speed);
  dolfinx::la::petsc::Matrix A(dolfinx::fem::petsc::create_matrix(*_a), false);
  dolfinx::fem::assemble_matrix(dolfinx::la::petsc::Matrix::set_block_fn(A.mat(), ADD_VALUES),
                                *_a, _bcs);
  petsc_check(MatAssemblyBegin(A.mat(), MAT_FLUSH_ASSEMBLY), "MatAssemblyBegin");
  petsc_check(MatAssemblyEnd(A.mat(), MAT_FLUSH_ASSEMBLY), "MatAssemblyEnd");
  dolfinx::fem::set_diagonal<T>(dolfinx::la::petsc::Matrix::set_fn(A.mat(), INSERT_VALUES), *_W,
                                _bcs);
  petsc_check(MatAssemblyBegin(A.mat(), MAT_FINAL_ASSEMBLY), "MatAssemblyBegin");
  petsc_check(MatAssemblyEnd(A.mat(), MAT_FINAL_ASSEMBLY), "MatAssemblyEnd");

  Function<T> rhs(_W);
  std::span<T> b = rhs.x()->mutable_array();
  dolfinx::fem::assemble_vector<T>(b, *_L);
  dolfinx::fem::apply_lifting<T>(b, {_a}, {_bcs}, {}, 1.0);
  rhs.x()->scatter_rev(std::plus<T>());
  dolfinx::fem::set_bc<T>(b, _bcs);

  Vec bv = dolfinx::la::petsc::create_vector_wrap(*rhs.x());
  Vec xv = dolfinx::la::petsc::create_vector_wrap(*_w->x());
  KSP ksp;
  PC pc;
  petsc_check(KSPCreate(_domain.mesh->comm(), &ksp), "KSPCreate");
  petsc_check(KSPSetOperators(ksp, A.mat(), A.mat()), "KSPSetOperators");
  petsc_check(KSPSetType(ksp, KSPPREONLY), "KSPSetType");
  petsc_check(KSPGetPC(ksp, &pc), "KSPGetPC");
  // The operator is symmetric (a symmetric form, Dirichlet rows and columns
  // both eliminated): MUMPS's L D L^T needs about half the time and memory
  // of LU.
  petsc_check(MatSetOption(A.mat(), MAT_SYMMETRIC, PETSC_TRUE), "MatSetOption");
  petsc_check(PCSetType(pc, PCCHOLESKY), "PCSetType");
  petsc_check(PCFactorSetMatSolverType(pc, MATSOLVERMUMPS), "PCFactorSetMatSolverType");
  petsc_check(KSPSetOptionsPrefix(ksp, "sphere_stokes_"), "KSPSetOptionsPrefix");
  petsc_check(KSPSetFromOptions(ksp), "KSPSetFromOptions");
  petsc_check(KSPSolve(ksp, bv, xv), "KSPSolve");
  KSPConvergedReason reason;
  petsc_check(KSPGetConvergedReason(ksp, &reason), "KSPGetConvergedReason");
  KSPDestroy(&ksp);
  VecDestroy(&bv);
  VecDestroy(&xv);
  if (reason < 0)
    throw std::runtime_error("SphereStokes: the direct (MUMPS L D L^T) solve failed (KSP reason "
                             + std::to_string(int(reason)) + ")");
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
          imap->size_global() * _W->dofmap()->index_map_bs()};
}

double sphere_shell_drag(double viscosity, double speed, double a, double b)
{
  const double l = a / b;
  const double K = (1 - std::pow(l, 5))
                   / (1 - 2.25 * l + 2.5 * std::pow(l, 3) - 2.25 * std::pow(l, 5) + std::pow(l, 6));
  return 6 * std::numbers::pi * viscosity * a * speed * K;
}

} // namespace liquepipe
