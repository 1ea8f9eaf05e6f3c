#include "common/NewtonSystem.h"
#include "common/Reproducibility.h"
#include "common/petsc_check.h"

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
  petsc_check(VecCreateGhostBlockWithArray(map->comm(), bs, bs * map->size_local(),
                                           bs * map->size_global(), ghosts.size(),
                                           ghosts.data(), _residual.data(), &_b),
              "VecCreateGhostBlockWithArray");
  _dx = dolfinx::la::petsc::create_vector_wrap(*_increment->x());
  _A = std::make_unique<dolfinx::la::petsc::Matrix>(
      dolfinx::fem::petsc::create_matrix(*_J), false);

  petsc_check(KSPCreate(map->comm(), &_ksp), "KSPCreate");
  petsc_check(KSPSetOptionsPrefix(_ksp, prefix.c_str()), "KSPSetOptionsPrefix");
  petsc_check(KSPSetType(_ksp, KSPPREONLY), "KSPSetType");
  PC pc;
  petsc_check(KSPGetPC(_ksp, &pc), "KSPGetPC");
  petsc_check(PCSetType(pc, PCLU), "PCSetType");
  petsc_check(PCFactorSetMatSolverType(pc, lu_package.c_str()), "PCFactorSetMatSolverType");
  // MUMPS under mpirun, bit for bit the same from run to run (measured
  // without these: a 2-rank run's forces differed by 5e-15 between runs):
  // - ICNTL(28) = 1: the analysis (fill-reducing ordering) on one rank,
  //   instead of PT-Scotch's parallel ordering, which orders the same matrix
  //   differently each time;
  // - ICNTL(13) = 1: the root front factorised by one rank instead of
  //   ScaLAPACK, whose reductions vary in order.
  // Both cost little on liquepipe's 2D matrices (small roots, cheap
  // orderings; README, "Reproducibility"). Values given in PETSC_OPTIONS win.
  if (lu_package == "mumps")
    for (const char* option : {"mat_mumps_icntl_28", "mat_mumps_icntl_13"})
    {
      const std::string key = "-" + prefix + option;
      PetscBool set = PETSC_FALSE;
      petsc_check(PetscOptionsHasName(nullptr, nullptr, key.c_str(), &set),
                  "PetscOptionsHasName");
      if (!set)
        petsc_check(PetscOptionsSetValue(nullptr, key.c_str(), "1"), "PetscOptionsSetValue");
    }
}

NewtonSystem::~NewtonSystem()
{
  if (_ksp)
    petsc_check_noexcept(KSPDestroy(&_ksp), "KSPDestroy");
  if (_b)
    petsc_check_noexcept(VecDestroy(&_b), "VecDestroy");
  if (_dx)
    petsc_check_noexcept(VecDestroy(&_dx), "VecDestroy");
}

void NewtonSystem::assemble_residual()
{
  std::fill(_residual.begin(), _residual.end(), 0.0);
  dolfinx::fem::assemble_vector<double>(std::span<double>(_residual), *_F);
  petsc_check(VecGhostUpdateBegin(_b, ADD_VALUES, SCATTER_REVERSE), "VecGhostUpdateBegin");
  petsc_check(VecGhostUpdateEnd(_b, ADD_VALUES, SCATTER_REVERSE), "VecGhostUpdateEnd");
}

void NewtonSystem::apply_boundary_conditions(std::span<const double> x)
{
  dolfinx::fem::set_bc<double>(std::span<double>(_residual.data(), _num_owned),
                               _bcs, x, -1.0);
}

void NewtonSystem::assemble_jacobian()
{
  Mat A = _A->mat();
  petsc_check(MatZeroEntries(A), "MatZeroEntries");
  dolfinx::fem::assemble_matrix(
      dolfinx::la::petsc::Matrix::set_block_fn(A, ADD_VALUES), *_J, _bcs);
  petsc_check(MatAssemblyBegin(A, MAT_FLUSH_ASSEMBLY), "MatAssemblyBegin");
  petsc_check(MatAssemblyEnd(A, MAT_FLUSH_ASSEMBLY), "MatAssemblyEnd");
  dolfinx::fem::set_diagonal<double>(
      dolfinx::la::petsc::Matrix::set_fn(A, INSERT_VALUES),
      *_J->function_spaces().at(0), _bcs);
  petsc_check(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY), "MatAssemblyBegin");
  petsc_check(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY), "MatAssemblyEnd");
}

KSPConvergedReason NewtonSystem::solve()
{
  petsc_check(KSPSetOperators(_ksp, _A->mat(), _A->mat()), "KSPSetOperators");
  petsc_check(KSPSolve(_ksp, _b, _dx), "KSPSolve");
  KSPConvergedReason reason;
  petsc_check(KSPGetConvergedReason(_ksp, &reason), "KSPGetConvergedReason");
  perturb_for_testing(_increment->x()->mutable_array()); // -DLIQUEPIPE_PERTURB=ON only
  return reason;
}

KSPConvergedReason NewtonSystem::solve_again(dolfinx::fem::Function<double>& b,
                                             dolfinx::fem::Function<double>& x)
{
  // Wrappers destroyed on every exit (a failed KSPSolve throws).
  struct Wrapped
  {
    Vec v;
    ~Wrapped() { petsc_check_noexcept(VecDestroy(&v), "VecDestroy"); }
  } bv{dolfinx::la::petsc::create_vector_wrap(*b.x())},
      xv{dolfinx::la::petsc::create_vector_wrap(*x.x())};
  petsc_check(KSPSolve(_ksp, bv.v, xv.v), "KSPSolve");
  KSPConvergedReason reason;
  petsc_check(KSPGetConvergedReason(_ksp, &reason), "KSPGetConvergedReason");
  perturb_for_testing(x.x()->mutable_array()); // -DLIQUEPIPE_PERTURB=ON only
  return reason;
}

} // namespace liquepipe
