#include "common/NewtonSystem.h"
#include "common/Log.h"
#include "common/Reproducibility.h"
#include "common/petsc_check.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/common/MPI.h>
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
namespace
{
/// The direct solve: factorisation `type` (PCLU, PCCHOLESKY) by `package`.
void set_factorization(PC pc, PCType type, const char* package)
{
  petsc_check(PCSetType(pc, type), "PCSetType");
  petsc_check(PCFactorSetMatSolverType(pc, package), "PCFactorSetMatSolverType");
}
} // namespace


NewtonSystem::NewtonSystem(
    std::shared_ptr<const dolfinx::fem::Form<double>> F,
    std::shared_ptr<const dolfinx::fem::Form<double>> J,
    std::vector<std::shared_ptr<const dolfinx::fem::DirichletBC<double>>> bcs,
    std::shared_ptr<dolfinx::fem::Function<double>> increment,
    const std::string& prefix, const std::string& lu_package)
    : _F(F), _J(J), _bcs(std::move(bcs)), _increment(increment), _lu_package(lu_package)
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

  // The direct insertion (assemble_jacobian) needs the one-rank AIJ layout.
  MatType type;
  petsc_check(MatGetType(_A->mat(), &type), "MatGetType");
  _direct_possible = dolfinx::MPI::size(map->comm()) == 1 and std::string(type) == MATSEQAIJ;
  _direct = _direct_possible;

  petsc_check(KSPCreate(map->comm(), &_ksp), "KSPCreate");
  petsc_check(KSPSetOptionsPrefix(_ksp, prefix.c_str()), "KSPSetOptionsPrefix");
  // The factor matrices MatGetFactor makes read their options (MUMPS's
  // -<prefix>mat_mumps_icntl_*) under the operator's factor prefix, which
  // PETSc 3.18 leaves empty: without this line every "-flow_mat_mumps_*"
  // option, ours below included, was silently ignored and the unprefixed
  // "-mat_mumps_*" ones reached every solver (found with -options_left).
  petsc_check(MatSetOptionsPrefixFactor(_A->mat(), prefix.c_str()),
              "MatSetOptionsPrefixFactor");
  petsc_check(KSPSetType(_ksp, KSPPREONLY), "KSPSetType");
  PC pc;
  petsc_check(KSPGetPC(_ksp, &pc), "KSPGetPC");
  set_factorization(pc, PCLU, lu_package.c_str());
  // MUMPS under mpirun, bit for bit the same from run to run (without
  // these a 2-rank run's forces differed between runs: README,
  // "Reproducibility"):
  // - ICNTL(28) = 1: the analysis (fill-reducing ordering) on one rank,
  //   instead of PT-Scotch's parallel ordering, which orders the same matrix
  //   differently each time;
  // - ICNTL(13) = 1: the root front factorised by one rank instead of
  //   ScaLAPACK, whose reductions vary in order.
  // Both cost little on liquepipe's 2D matrices (small roots, cheap
  // orderings; README, "Reproducibility"). Values given in PETSC_OPTIONS win.
  //
  // SuperLU_DIST pivots statically; Debian's has no MC64 row permutation
  // (HSL licence), so the zero pressure block of a saddle-point system
  // stops it at a zero pivot. Tiny pivots replaced (a factorisation of a
  // nearby matrix) and iterative refinement against the true matrix make
  // it solve them (forces equal to MUMPS's to round-off, at a few times its
  // cost: demos/drag/README.md, solver.lu_package). Values in PETSC_OPTIONS
  // win.
  using Option = std::pair<const char*, const char*>;
  std::vector<Option> defaults;
  if (lu_package == "mumps")
    defaults = {{"mat_mumps_icntl_28", "1"}, {"mat_mumps_icntl_13", "1"}};
  else if (lu_package == "superlu_dist")
    defaults = {{"mat_superlu_dist_replacetinypivot", "true"},
                {"mat_superlu_dist_iterrefine", "true"}};
  for (auto [option, value] : defaults)
  {
    const std::string key = "-" + prefix + option;
    PetscBool set = PETSC_FALSE;
    petsc_check(PetscOptionsHasName(nullptr, nullptr, key.c_str(), &set), "PetscOptionsHasName");
    if (!set)
      petsc_check(PetscOptionsSetValue(nullptr, key.c_str(), value), "PetscOptionsSetValue");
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

const std::vector<std::int32_t>& NewtonSystem::positions_of(const dolfinx::fem::Form<double>& J)
{
  auto it = _positions.find(&J);
  if (it != _positions.end())
    return it->second;
  Mat A = _A->mat();
  PetscInt n;
  const PetscInt *ia, *ja;
  PetscBool done;
  petsc_check(MatGetRowIJ(A, 0, PETSC_FALSE, PETSC_FALSE, &n, &ia, &ja, &done), "MatGetRowIJ");
  if (!done)
    throw std::logic_error("NewtonSystem: no CSR structure of the Jacobian");
  _nonzeros = ia[n];
  const int bs0 = J.function_spaces().at(0)->dofmap()->bs();
  const int bs1 = J.function_spaces().at(1)->dofmap()->bs();
  std::vector<std::int32_t> positions;
  // The entries in the order of the assembler's value blocks (row-major,
  // block rows and columns expanded).
  auto record = [&](std::span<const std::int32_t> rows, std::span<const std::int32_t> cols,
                    std::span<const double>) -> int
  {
    for (std::int32_t r : rows)
      for (int k0 = 0; k0 < bs0; ++k0)
      {
        const PetscInt row = PetscInt(r) * bs0 + k0;
        const PetscInt *begin = ja + ia[row], *end = ja + ia[row + 1];
        for (std::int32_t c : cols)
          for (int k1 = 0; k1 < bs1; ++k1)
          {
            const PetscInt col = PetscInt(c) * bs1 + k1;
            const PetscInt* p = std::lower_bound(begin, end, col);
            if (p == end or *p != col)
              throw std::logic_error("NewtonSystem: an entry outside the Jacobian's sparsity");
            positions.push_back(std::int32_t(p - ja));
          }
      }
    return 0;
  };
  dolfinx::fem::assemble_matrix<double>(record, J, _bcs);
  petsc_check(MatRestoreRowIJ(A, 0, PETSC_FALSE, PETSC_FALSE, &n, &ia, &ja, &done),
              "MatRestoreRowIJ");
  return _positions.emplace(&J, std::move(positions)).first->second;
}

void NewtonSystem::assemble_jacobian()
{
  Mat A = _A->mat();
  if (_direct and _positions.count(_J.get()))
  {
    // One rank: the element matrices added straight into the AIJ value
    // array at recorded positions, instead of MatSetValuesLocal's index
    // maps and per-row searches, a large share of a run's assembly
    // (demos/drag/README.md, the profiles of issue 22). The sums are the
    // same, in the same order.
    const std::vector<std::int32_t>& positions = _positions.at(_J.get());
    PetscScalar* a;
    petsc_check(MatSeqAIJGetArray(A, &a), "MatSeqAIJGetArray");
    std::fill(a, a + _nonzeros, 0.0);
    std::size_t k = 0;
    auto add = [&](std::span<const std::int32_t>, std::span<const std::int32_t>,
                   std::span<const double> values) -> int
    {
      if (k + values.size() > positions.size())
        throw std::logic_error("NewtonSystem: the assembler's order changed");
      const std::int32_t* p = positions.data() + k;
      for (std::size_t i = 0; i < values.size(); ++i)
        a[p[i]] += values[i];
      k += values.size();
      return 0;
    };
    dolfinx::fem::assemble_matrix<double>(add, *_J, _bcs);
    petsc_check(MatSeqAIJRestoreArray(A, &a), "MatSeqAIJRestoreArray");
    if (k != positions.size())
      throw std::logic_error("NewtonSystem: the assembler's order changed");
  }
  else
  {
    petsc_check(MatZeroEntries(A), "MatZeroEntries");
    dolfinx::fem::assemble_matrix(
        dolfinx::la::petsc::Matrix::set_block_fn(A, ADD_VALUES), *_J, _bcs);
    petsc_check(MatAssemblyBegin(A, MAT_FLUSH_ASSEMBLY), "MatAssemblyBegin");
    petsc_check(MatAssemblyEnd(A, MAT_FLUSH_ASSEMBLY), "MatAssemblyEnd");
  }
  dolfinx::fem::set_diagonal<double>(
      dolfinx::la::petsc::Matrix::set_fn(A, INSERT_VALUES),
      *_J->function_spaces().at(0), _bcs);
  petsc_check(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY), "MatAssemblyBegin");
  petsc_check(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY), "MatAssemblyEnd");
  // The sparsity exists once the matrix was assembled through PETSc: the
  // positions of this form's entries for the next assemblies.
  if (_direct)
    positions_of(*_J);
}

void NewtonSystem::use_symmetric_factorization(bool iterative_scaling)
{
  _iterative_scaling = iterative_scaling;
  if (_lu_package != "mumps")
    return;
  PC pc;
  petsc_check(KSPGetPC(_ksp, &pc), "KSPGetPC");
  set_factorization(pc, PCCHOLESKY, MATSOLVERMUMPS);
  _symmetric = true;
  _symmetry_checked = false;
}

void NewtonSystem::check_symmetry()
{
  // MUMPS's L D L^T reads one triangle only: an unsymmetric J would give a
  // wrong Newton direction (slower or failed convergence, same fixed point).
  _symmetry_checked = true;
  PC pc;
  petsc_check(KSPGetPC(_ksp, &pc), "KSPGetPC");
  PCType pc_type;
  petsc_check(PCGetType(pc, &pc_type), "PCGetType");
  if (!pc_type or std::string(pc_type) != PCCHOLESKY)
  {
    _symmetric = false; // PETSC_OPTIONS chose another factorisation
    return;
  }
  Mat A = _A->mat();
  PetscReal scale;
  petsc_check(MatNorm(A, NORM_INFINITY, &scale), "MatNorm");
  PetscBool symmetric = PETSC_FALSE;
  petsc_check(MatIsSymmetric(A, 1e-10 * scale, &symmetric), "MatIsSymmetric");
  if (symmetric)
    return;
  const char* prefix;
  petsc_check(KSPGetOptionsPrefix(_ksp, &prefix), "KSPGetOptionsPrefix");
  logger()->warn("{}: the Jacobian is not symmetric; factorised by LU instead of L D L^T",
                 prefix ? prefix : "newton system");
  set_factorization(pc, PCLU, MATSOLVERMUMPS);
  _symmetric = false;
}

void NewtonSystem::configure_factorization()
{
  // MUMPS scaling, set on each new factor matrix (so no other solver
  // inherits it; a value in PETSC_OPTIONS wins):
  // - LU: one pass of row and column max-norm scaling (ICNTL(8) = 4)
  //   instead of the automatic choice, which on these matrices recomputed
  //   an iterative simultaneous scaling at every numeric factorisation
  //   (the same iterates to round-off; no scaling at all cost pivoting on
  //   the plastic limit: demos/drag/README.md, issue 22's item 2);
  // - L D L^T: MUMPS's automatic choice, or where asked the symmetric
  //   iterative scaling (ICNTL(8) = 7; row and column scaling does not
  //   apply): the automatic choice left the interior point's rigid-plastic
  //   limit (tangents ~ s/t in the plugs) stalled; 7 costs factorisation
  //   time (demos/drag/README.md, issue 22's item 5).
  PC pc;
  petsc_check(KSPGetPC(_ksp, &pc), "KSPGetPC");
  PCType pc_type;
  petsc_check(PCGetType(pc, &pc_type), "PCGetType");
  MatSolverType package;
  petsc_check(PCFactorGetMatSolverType(pc, &package), "PCFactorGetMatSolverType");
  if (!pc_type or !package or std::string(package) != MATSOLVERMUMPS)
    return;
  const bool lu = std::string(pc_type) == PCLU;
  if (!lu and (std::string(pc_type) != PCCHOLESKY or !_iterative_scaling))
    return;
  petsc_check(PCFactorSetUpMatSolverType(pc), "PCFactorSetUpMatSolverType");
  Mat F;
  petsc_check(PCFactorGetMatrix(pc, &F), "PCFactorGetMatrix");
  if (F == _configured_factor)
    return;
  _configured_factor = F;
  const char* prefix;
  petsc_check(KSPGetOptionsPrefix(_ksp, &prefix), "KSPGetOptionsPrefix");
  const std::string key = "-" + std::string(prefix ? prefix : "") + "mat_mumps_icntl_8";
  PetscBool set = PETSC_FALSE;
  petsc_check(PetscOptionsHasName(nullptr, nullptr, key.c_str(), &set), "PetscOptionsHasName");
  if (!set)
    petsc_check(MatMumpsSetIcntl(F, 8, lu ? 4 : 7), "MatMumpsSetIcntl");
}

KSPConvergedReason NewtonSystem::solve()
{
  petsc_check(KSPSetOperators(_ksp, _A->mat(), _A->mat()), "KSPSetOperators");
  if (_symmetric and !_symmetry_checked)
    check_symmetry();
  configure_factorization();
  petsc_check(KSPSolve(_ksp, _b, _dx), "KSPSolve");
  KSPConvergedReason reason;
  petsc_check(KSPGetConvergedReason(_ksp, &reason), "KSPGetConvergedReason");
  perturb_for_testing(_increment->x()->mutable_array()); // -DLIQUEPIPE_PERTURB=ON only
  return reason;
}

Mat NewtonSystem::jacobian() const { return _A->mat(); }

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
