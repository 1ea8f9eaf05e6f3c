#include "NewtonSystem.h"

#include <algorithm>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/DirichletBC.h>
#include <dolfinx/fem/Form.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/fem/assembler.h>
#include <dolfinx/fem/petsc.h>
#include <dolfinx/la/Vector.h>
#include <dolfinx/la/petsc.h>

namespace liquepipe
{

NewtonSystem::NewtonSystem(
    std::shared_ptr<const dolfinx::fem::Form<double>> F,
    std::shared_ptr<const dolfinx::fem::Form<double>> J,
    std::vector<std::shared_ptr<const dolfinx::fem::DirichletBC<double>>> bcs,
    std::shared_ptr<dolfinx::fem::Function<double>> increment,
    const std::string& prefix, const std::string& lu_package)
    : _F(F), _J(J), _bcs(std::move(bcs)), _increment(increment)
{
  auto V = _F->function_spaces().at(0);
  auto map = V->dofmap()->index_map;
  const int bs = V->dofmap()->index_map_bs();
  _num_owned = bs * map->size_local();
  _residual.assign(bs * (map->size_local() + map->num_ghosts()), 0.0);
  std::vector<PetscInt> ghosts(map->ghosts().begin(), map->ghosts().end());
  VecCreateGhostBlockWithArray(map->comm(), bs, bs * map->size_local(),
                               bs * map->size_global(), ghosts.size(),
                               ghosts.data(), _residual.data(), &_b);
  _dx = dolfinx::la::petsc::create_vector_wrap(*_increment->x());
  _A = std::make_unique<dolfinx::la::petsc::Matrix>(
      dolfinx::fem::petsc::create_matrix(*_J), false);

  KSPCreate(map->comm(), &_ksp);
  KSPSetOptionsPrefix(_ksp, prefix.c_str());
  KSPSetType(_ksp, KSPPREONLY);
  PC pc;
  KSPGetPC(_ksp, &pc);
  PCSetType(pc, PCLU);
  PCFactorSetMatSolverType(pc, lu_package.c_str());
}

NewtonSystem::~NewtonSystem()
{
  if (_ksp)
    KSPDestroy(&_ksp);
  if (_b)
    VecDestroy(&_b);
  if (_dx)
    VecDestroy(&_dx);
}

void NewtonSystem::assemble_residual()
{
  std::fill(_residual.begin(), _residual.end(), 0.0);
  dolfinx::fem::assemble_vector<double>(std::span<double>(_residual), *_F);
  VecGhostUpdateBegin(_b, ADD_VALUES, SCATTER_REVERSE);
  VecGhostUpdateEnd(_b, ADD_VALUES, SCATTER_REVERSE);
}

void NewtonSystem::apply_boundary_conditions(std::span<const double> x)
{
  dolfinx::fem::set_bc<double>(std::span<double>(_residual.data(), _num_owned),
                               _bcs, x, -1.0);
}

void NewtonSystem::assemble_jacobian()
{
  Mat A = _A->mat();
  MatZeroEntries(A);
  dolfinx::fem::assemble_matrix(
      dolfinx::la::petsc::Matrix::set_block_fn(A, ADD_VALUES), *_J, _bcs);
  MatAssemblyBegin(A, MAT_FLUSH_ASSEMBLY);
  MatAssemblyEnd(A, MAT_FLUSH_ASSEMBLY);
  dolfinx::fem::set_diagonal<double>(
      dolfinx::la::petsc::Matrix::set_fn(A, INSERT_VALUES),
      *_J->function_spaces().at(0), _bcs);
  MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY);
  MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY);
}

KSPConvergedReason NewtonSystem::solve()
{
  KSPSetOperators(_ksp, _A->mat(), _A->mat());
  KSPSolve(_ksp, _b, _dx);
  KSPConvergedReason reason;
  KSPGetConvergedReason(_ksp, &reason);
  return reason;
}

KSPConvergedReason NewtonSystem::solve_again(dolfinx::fem::Function<double>& b,
                                             dolfinx::fem::Function<double>& x)
{
  Vec bv = dolfinx::la::petsc::create_vector_wrap(*b.x());
  Vec xv = dolfinx::la::petsc::create_vector_wrap(*x.x());
  KSPSolve(_ksp, bv, xv);
  VecDestroy(&bv);
  VecDestroy(&xv);
  KSPConvergedReason reason;
  KSPGetConvergedReason(_ksp, &reason);
  return reason;
}

} // namespace liquepipe
