// liquepipe — direct or block-preconditioned Krylov solve of a P2/P1
// saddle-point system.
#include "flow/SaddlePointSolver.h"

#include "common/fem_names.h"
#include "common/petsc_check.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <utility>
#include <vector>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/DofMap.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/mesh/Mesh.h>

namespace liquepipe
{
namespace
{
/// Put `value` under -<prefix><key> unless the user gave that option
/// (PETSC_OPTIONS or the command line win); the names set are added to
/// `set_here`, to be cleared when the solver goes.
void default_option(const std::string& prefix, const std::string& key, const std::string& value,
                    std::vector<std::string>& set_here)
{
  const std::string name = "-" + prefix + key;
  PetscBool set = PETSC_FALSE;
  petsc_check(PetscOptionsHasName(nullptr, nullptr, name.c_str(), &set), "PetscOptionsHasName");
  if (!set)
  {
    petsc_check(PetscOptionsSetValue(nullptr, name.c_str(), value.c_str()),
                "PetscOptionsSetValue");
    set_here.push_back(name);
  }
}

/// The owned dofs of sub-space `i` of W as global W indices, node by node
/// (the components of a vector node next to each other), and, for a vector
/// sub-space, the coordinates of those nodes (gdim per node).
struct SubSpaceDofs
{
  std::vector<PetscInt> global;
  std::vector<double> coordinates;
  int block_size;
};

SubSpaceDofs owned_dofs(const FunctionSpace& W, int i)
{
  auto [Vi, to_W] = W.sub({i})->collapse();
  const int bs = Vi.dofmap()->index_map_bs();
  const std::int32_t owned_nodes = Vi.dofmap()->index_map->size_local();
  auto Wmap = W.dofmap()->index_map;
  if (W.dofmap()->index_map_bs() != 1)
    throw std::logic_error("SaddlePointSolver: the mixed space must have block size 1");
  std::vector<std::int32_t> local(to_W.begin(), to_W.begin() + bs * owned_nodes);
  for (std::int32_t d : local)
    if (d >= Wmap->size_local())
      throw std::logic_error("SaddlePointSolver: an owned sub-space dof is a ghost of W");
  std::vector<std::int64_t> global(local.size());
  Wmap->local_to_global(local, global);
  // PCFIELDSPLIT (Schur) needs each split's indices sorted. dolfinx numbers
  // the components of a vector node consecutively (checked here): sorting
  // the nodes by their first index keeps them together, so the velocity
  // block keeps block size gdim for the multigrid.
  std::vector<std::int32_t> order(owned_nodes);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](auto m, auto n) { return global[bs * m] < global[bs * n]; });
  bool blocked = true;
  for (std::int32_t n = 0; n < owned_nodes and blocked; ++n)
    for (int c = 1; c < bs; ++c)
      blocked = blocked and global[bs * n + c] == global[bs * n] + c;
  SubSpaceDofs dofs{{}, {}, blocked ? bs : 1};
  dofs.global.reserve(global.size());
  for (std::int32_t n : order)
    for (int c = 0; c < bs; ++c)
      dofs.global.push_back(global[bs * n + c]);
  if (!blocked)
    std::sort(dofs.global.begin(), dofs.global.end());
  if (bs > 1)
  {
    const int gdim = W.mesh()->geometry().dim();
    const std::vector<double> x = Vi.tabulate_dof_coordinates(false); // (nodes, 3)
    dofs.coordinates.reserve(gdim * owned_nodes);
    for (std::int32_t n : order)
      for (int c = 0; c < gdim; ++c)
        dofs.coordinates.push_back(x[3 * n + c]);
  }
  return dofs;
}
} // namespace

std::vector<std::int32_t> smallest_global_dof(const FunctionSpace& V,
                                              const std::vector<std::int32_t>& dofs)
{
  auto imap = V.dofmap()->index_map;
  const int bs = V.dofmap()->index_map_bs();
  std::vector<std::int32_t> blocks(dofs.size());
  std::transform(dofs.begin(), dofs.end(), blocks.begin(), [bs](auto d) { return d / bs; });
  std::vector<std::int64_t> global(blocks.size());
  imap->local_to_global(blocks, global);
  std::int64_t best = std::numeric_limits<std::int64_t>::max(), best_all = 0;
  for (std::size_t k = 0; k < blocks.size(); ++k)
    if (blocks[k] < imap->size_local())
      best = std::min(best, bs * global[k] + dofs[k] % bs);
  MPI_Allreduce(&best, &best_all, 1, MPI_INT64_T, MPI_MIN, V.mesh()->comm());
  std::vector<std::int32_t> pin;
  for (std::size_t k = 0; k < blocks.size(); ++k)
    if (bs * global[k] + dofs[k] % bs == best_all)
      pin.push_back(dofs[k]);
  return pin;
}

LinearMethod linear_method(const std::string& name)
{
  if (name == "direct")
    return LinearMethod::direct;
  if (name == "iterative")
    return LinearMethod::iterative;
  throw std::invalid_argument("unknown linear solver \"" + name
                              + "\" (allowed: \"direct\", \"iterative\")");
}

std::string to_string(LinearMethod m)
{
  return m == LinearMethod::direct ? "direct" : "iterative";
}

SaddlePointSolver::SaddlePointSolver(const FunctionSpace& W,
                                     const LinearSolverParameters& parameters,
                                     const std::string& prefix, bool symmetric)
    : _parameters(parameters), _prefix(prefix)
{
  const auto& p = _parameters;
  if (!(p.relative_tolerance > 0 and p.relative_tolerance < 1))
    throw std::invalid_argument("linear relative_tolerance = " + std::to_string(p.relative_tolerance)
                                + " (allowed: 0 < value < 1)");
  if (p.max_iterations < 1 or p.restart < 1)
    throw std::invalid_argument("linear max_iterations and restart must be at least 1");
  if (p.velocity_multigrid != "gamg" and p.velocity_multigrid != "hypre")
    throw std::invalid_argument("velocity_multigrid = \"" + p.velocity_multigrid
                                + "\" (allowed: \"gamg\", \"hypre\")");
  MPI_Comm comm = W.mesh()->comm();
  petsc_check(KSPCreate(comm, &_ksp), "KSPCreate");
  petsc_check(KSPSetOptionsPrefix(_ksp, prefix.c_str()), "KSPSetOptionsPrefix");
  PC pc;
  petsc_check(KSPGetPC(_ksp, &pc), "KSPGetPC");
  if (p.method == LinearMethod::direct)
  {
    petsc_check(KSPSetType(_ksp, KSPPREONLY), "KSPSetType");
    // A symmetric saddle point: MUMPS's L D L^T needs about half the time
    // and memory of LU (measured on the sphere, flow3d.sphere_shell).
    petsc_check(PCSetType(pc, symmetric ? PCCHOLESKY : PCLU), "PCSetType");
    petsc_check(PCFactorSetMatSolverType(pc, MATSOLVERMUMPS), "PCFactorSetMatSolverType");
    // Reproducible under mpirun (NewtonSystem.cpp says why).
    default_option(prefix, "mat_mumps_icntl_28", "1", _defaults);
    default_option(prefix, "mat_mumps_icntl_13", "1", _defaults);
  }
  else
  {
    petsc_check(KSPSetType(_ksp, KSPFGMRES), "KSPSetType");
    petsc_check(KSPGMRESSetRestart(_ksp, p.restart), "KSPGMRESSetRestart");
    petsc_check(KSPSetTolerances(_ksp, p.relative_tolerance, p.absolute_tolerance, PETSC_DEFAULT,
                                 p.max_iterations),
                "KSPSetTolerances");
    configure_fieldsplit(W);
  }
  petsc_check(KSPSetFromOptions(_ksp), "KSPSetFromOptions");
}

void SaddlePointSolver::configure_fieldsplit(const FunctionSpace& W)
{
  MPI_Comm comm = W.mesh()->comm();
  PC pc;
  petsc_check(KSPGetPC(_ksp, &pc), "KSPGetPC");
  petsc_check(PCSetType(pc, PCFIELDSPLIT), "PCSetType");
  const SubSpaceDofs u = owned_dofs(W, 0), p = owned_dofs(W, 1);
  _pressure_dofs = p.global;
  IS is_u, is_p;
  petsc_check(ISCreateGeneral(comm, u.global.size(), u.global.data(), PETSC_COPY_VALUES, &is_u),
              "ISCreateGeneral");
  petsc_check(ISCreateGeneral(comm, p.global.size(), p.global.data(), PETSC_COPY_VALUES, &is_p),
              "ISCreateGeneral");

  // Near-null space of the velocity block: the rigid-body modes (3 in 2D,
  // 6 in 3D). PCFIELDSPLIT gives it to the block's matrix ("nearnullspace"
  // composed on the split's IS); GAMG builds its coarse spaces from it. It
  // needs the nodes' components together (owned_dofs), on every rank.
  int blocked = u.block_size > 1, blocked_all = 0;
  MPI_Allreduce(&blocked, &blocked_all, 1, MPI_INT, MPI_MIN, comm);
  if (blocked_all)
  {
    petsc_check(ISSetBlockSize(is_u, u.block_size), "ISSetBlockSize");
    Vec coords;
    petsc_check(VecCreateMPI(comm, u.coordinates.size(), PETSC_DETERMINE, &coords),
                "VecCreateMPI");
    petsc_check(VecSetBlockSize(coords, u.block_size), "VecSetBlockSize");
    PetscScalar* c;
    petsc_check(VecGetArray(coords, &c), "VecGetArray");
    std::copy(u.coordinates.begin(), u.coordinates.end(), c);
    petsc_check(VecRestoreArray(coords, &c), "VecRestoreArray");
    MatNullSpace rigid;
    petsc_check(MatNullSpaceCreateRigidBody(coords, &rigid), "MatNullSpaceCreateRigidBody");
    petsc_check(PetscObjectCompose((PetscObject)is_u, "nearnullspace", (PetscObject)rigid),
                "PetscObjectCompose");
    petsc_check(MatNullSpaceDestroy(&rigid), "MatNullSpaceDestroy");
    petsc_check(VecDestroy(&coords), "VecDestroy");
  }

  petsc_check(PCFieldSplitSetIS(pc, "u", is_u), "PCFieldSplitSetIS");
  petsc_check(PCFieldSplitSetIS(pc, "p", is_p), "PCFieldSplitSetIS");
  petsc_check(ISDestroy(&is_u), "ISDestroy");
  petsc_check(ISDestroy(&is_p), "ISDestroy");
  petsc_check(PCFieldSplitSetType(pc, PC_COMPOSITE_SCHUR), "PCFieldSplitSetType");
  // Upper: one velocity V-cycle and one Schur solve per iteration (the
  // full factorisation costs a second V-cycle for a few iterations less).
  petsc_check(PCFieldSplitSetSchurFactType(pc, PC_FIELDSPLIT_SCHUR_FACT_UPPER),
              "PCFieldSplitSetSchurFactType");
  // S is approximated by P's pressure block, -(1/eta) M_p.
  petsc_check(PCFieldSplitSetSchurPre(pc, PC_FIELDSPLIT_SCHUR_PRE_A11, nullptr),
              "PCFieldSplitSetSchurPre");

  default_option(_prefix, "fieldsplit_u_ksp_type", "preonly", _defaults);
  default_option(_prefix, "fieldsplit_u_pc_type", _parameters.velocity_multigrid, _defaults);
  if (_parameters.velocity_multigrid == "hypre")
  {
    default_option(_prefix, "fieldsplit_u_pc_hypre_type", "boomeramg", _defaults);
    // Nodal coarsening for the vector block (the notes' advice).
    default_option(_prefix, "fieldsplit_u_pc_hypre_boomeramg_nodal_coarsen", "6", _defaults);
    default_option(_prefix, "fieldsplit_u_pc_hypre_boomeramg_vec_interp_variant", "3", _defaults);
  }
  default_option(_prefix, "fieldsplit_p_ksp_type", "preonly", _defaults);
  // The P1 mass matrix is spectrally equivalent to its diagonal.
  default_option(_prefix, "fieldsplit_p_pc_type", "jacobi", _defaults);
}

SaddlePointSolver::~SaddlePointSolver()
{
  if (_ksp)
    petsc_check_noexcept(KSPDestroy(&_ksp), "KSPDestroy");
  // Our defaults must not become the next solver's "user options".
  for (const std::string& name : _defaults)
    petsc_check_noexcept(PetscOptionsClearValue(nullptr, name.c_str()), "PetscOptionsClearValue");
}

void SaddlePointSolver::set_operators(Mat A, Mat P, bool constant_pressure)
{
  if (_parameters.method == LinearMethod::direct)
  {
    petsc_check(MatSetOptionsPrefixFactor(A, _prefix.c_str()), "MatSetOptionsPrefixFactor");
    // A matrix an iterative solver had (a retry with this one) may still
    // carry the constant-pressure null space, which the pinned pressure
    // contradicts.
    petsc_check(MatSetNullSpace(A, nullptr), "MatSetNullSpace");
    petsc_check(MatSetTransposeNullSpace(A, nullptr), "MatSetTransposeNullSpace");
    petsc_check(KSPSetOperators(_ksp, A, A), "KSPSetOperators");
  }
  else
  {
    if (P == nullptr)
      throw std::logic_error("SaddlePointSolver: the iterative method needs the matrix P");
    petsc_check(KSPSetOperators(_ksp, A, P), "KSPSetOperators");
    if (constant_pressure)
    {
      Vec one;
      petsc_check(MatCreateVecs(A, &one, nullptr), "MatCreateVecs");
      petsc_check(VecSet(one, 0.0), "VecSet");
      std::vector<PetscScalar> ones(_pressure_dofs.size(), 1.0);
      petsc_check(VecSetValues(one, _pressure_dofs.size(), _pressure_dofs.data(), ones.data(),
                               INSERT_VALUES),
                  "VecSetValues");
      petsc_check(VecAssemblyBegin(one), "VecAssemblyBegin");
      petsc_check(VecAssemblyEnd(one), "VecAssemblyEnd");
      petsc_check(VecNormalize(one, nullptr), "VecNormalize");
      MatNullSpace constant;
      petsc_check(MatNullSpaceCreate(PetscObjectComm((PetscObject)A), PETSC_FALSE, 1, &one,
                                     &constant),
                  "MatNullSpaceCreate");
      // A is symmetric: the same space is its transpose's null space, which
      // makes KSP project the right-hand side onto the consistent ones.
      petsc_check(MatSetNullSpace(A, constant), "MatSetNullSpace");
      petsc_check(MatSetTransposeNullSpace(A, constant), "MatSetTransposeNullSpace");
      petsc_check(MatNullSpaceDestroy(&constant), "MatNullSpaceDestroy");
      petsc_check(VecDestroy(&one), "VecDestroy");
    }
  }
}

void SaddlePointSolver::set_tolerances(double rtol, double atol)
{
  assert(rtol > 0 and rtol < 1 and atol >= 0);
  if (_parameters.method == LinearMethod::iterative)
    petsc_check(KSPSetTolerances(_ksp, rtol, atol, PETSC_DEFAULT, _parameters.max_iterations),
                "KSPSetTolerances");
}

int SaddlePointSolver::solve(Vec b, Vec x, bool nonzero_guess)
{
  if (_parameters.method == LinearMethod::iterative)
    petsc_check(KSPSetInitialGuessNonzero(_ksp, nonzero_guess ? PETSC_TRUE : PETSC_FALSE),
                "KSPSetInitialGuessNonzero");
  petsc_check(KSPSolve(_ksp, b, x), "KSPSolve");
  KSPConvergedReason reason;
  petsc_check(KSPGetConvergedReason(_ksp, &reason), "KSPGetConvergedReason");
  PetscInt iterations = 0;
  petsc_check(KSPGetIterationNumber(_ksp, &iterations), "KSPGetIterationNumber");
  if (reason < 0)
  {
    const std::string what = _parameters.method == LinearMethod::direct
                                 ? "the direct (MUMPS) solve"
                                 : "FGMRES (" + std::to_string(iterations) + " iterations)";
    throw LinearSolveError(
        "saddle-point solve (" + _prefix + "): " + what + " failed, KSP reason "
        + std::string(KSPConvergedReasons[reason]) + " (" + std::to_string(int(reason))
        + (_parameters.method == LinearMethod::direct
               ? std::string(")")
               : "); raise solver.linear_max_iterations (now "
                     + std::to_string(_parameters.max_iterations)
                     + ") or set solver.linear = \"direct\" (a slab one element thick, whose "
                       "vertices are all on the boundary, stalls the Schur preconditioner)"));
  }
  const int n = _parameters.method == LinearMethod::direct ? 1 : int(iterations);
  _total_iterations += n;
  return n;
}

} // namespace liquepipe
