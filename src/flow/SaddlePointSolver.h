// liquepipe — the linear solver of a Taylor–Hood (P2/P1) saddle-point
// system: sparse direct (MUMPS) or Krylov with a block preconditioner whose
// iteration count does not grow with the mesh (issue 38, "linear algebra
// that scales"; ../shared/scalable-solvers-notes.md).
#pragma once

#include "common/dolfinx_fwd.h"

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <petscksp.h>

namespace liquepipe
{

/// How a saddle-point system is solved.
enum class LinearMethod
{
  direct,   ///< MUMPS: L D L^T for a symmetric operator, else LU
  iterative ///< FGMRES, Schur-complement block preconditioner (below)
};

/// @brief Parameters of the saddle-point solve, with their defaults.
///
/// The iterative method: FGMRES on the monolithic matrix, preconditioned by
/// the upper block factorisation [A B^T; 0 S]^-1 (PCFIELDSPLIT, Schur). The
/// velocity block A by one V-cycle of algebraic multigrid (GAMG with the
/// six rigid-body modes as near-null space, or BoomerAMG); the Schur
/// complement S = -B A^-1 B^T by the pressure mass matrix weighted by the
/// inverse viscosity, -(1/eta) M_p, which is spectrally equivalent to S for
/// a constant viscosity and degrades as the viscosity contrast grows
/// (measured, demos/three_d/README.md), applied by Jacobi.
struct LinearSolverParameters
{
  LinearMethod method = LinearMethod::direct;
  double relative_tolerance = 1e-10; ///< FGMRES, on the preconditioned residual norm
  double absolute_tolerance = 1e-50; ///< FGMRES (effectively off)
  int max_iterations = 1000;         ///< FGMRES iterations before failure
  int restart = 200;                 ///< FGMRES restart length
  std::string velocity_multigrid = "gamg"; ///< "gamg" or "hypre" (BoomerAMG)
};

/// @brief Of the dofs `dofs` (local indices of V, a sub-space or a
/// collapsed space) the one with the smallest global index, on the ranks
/// that hold it (owned or ghost; empty elsewhere): a point to pin a
/// pressure defined up to a constant, the same on every partition.
std::vector<std::int32_t> smallest_global_dof(const dolfinx::fem::FunctionSpace& V,
                                              const std::vector<std::int32_t>& dofs);

/// @brief Parse "direct" | "iterative"; throws std::invalid_argument naming
/// the allowed values.
LinearMethod linear_method(const std::string& name);
/// The name of a method, as in the configs.
std::string to_string(LinearMethod m);

/// A linear solve that failed (its KSP reason in the message): callers may
/// retry with the direct method.
class LinearSolveError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

/// @brief A KSP for the system on a mixed space W = (P2 vector, P1 scalar),
/// set up for `parameters` and configured further by the PETSc options under
/// `prefix` (e.g. -<prefix>ksp_monitor, -<prefix>fieldsplit_0_pc_type).
///
/// For the iterative method it splits W by the index sets of its two
/// sub-spaces (velocity dofs node by node, so that the velocity block has
/// block size gdim for the multigrid) and attaches the rigid-body modes of
/// the velocity dof coordinates. The KSP is built once per mesh; the
/// preconditioner is rebuilt when the operators change (set_operators).
class SaddlePointSolver
{
public:
  /// @param[in] W the mixed space of the unknown (velocity, pressure)
  /// @param[in] parameters the method and its tolerances
  /// @param[in] prefix PETSc options prefix
  /// @param[in] symmetric the operator is symmetric (direct: L D L^T)
  SaddlePointSolver(const dolfinx::fem::FunctionSpace& W,
                    const LinearSolverParameters& parameters, const std::string& prefix,
                    bool symmetric);
  ~SaddlePointSolver();
  SaddlePointSolver(const SaddlePointSolver&) = delete;
  SaddlePointSolver& operator=(const SaddlePointSolver&) = delete;

  /// @brief The operator A and the matrix P the preconditioner is built
  /// from. For the iterative method P must hold A's velocity block and, in
  /// its pressure block, the Schur approximation -(1/eta) M_p; the direct
  /// method factorises A and ignores P.
  /// @param[in] A the operator
  /// @param[in] P the preconditioning matrix (iterative method only)
  /// @param[in] constant_pressure the pressure is defined up to a constant
  /// and is not pinned (enclosed flow): the constant is A's null space,
  /// removed by the Krylov method. Pinning one pressure dof instead leaves
  /// FGMRES a badly preconditioned mode (a plateau of some 25 iterations on
  /// the sphere); the direct method needs the pin.
  void set_operators(Mat A, Mat P, bool constant_pressure = false);

  /// @brief Solve A x = b. Throws std::runtime_error with the KSP's reason
  /// if the solve fails (divergence, iteration limit).
  /// @param[in] nonzero_guess the Krylov method starts from x (the direct
  /// method ignores it); otherwise from zero
  /// @return the Krylov iterations of this solve (1 for the direct method)
  int solve(Vec b, Vec x, bool nonzero_guess = false);

  /// @brief The residual tolerances of the iterative method for the next
  /// solves (the direct method ignores them). A Newton method sets the
  /// absolute one from the size of its first residual, so that a
  /// right-hand side already at round-off (the last Newton check) ends the
  /// solve at once instead of asking FGMRES for a relative 1e-10 of
  /// round-off, which it cannot reach; and it may loosen the relative one
  /// while far from the solution (inexact Newton).
  /// @param[in] rtol relative tolerance (0 < rtol < 1)
  /// @param[in] atol absolute tolerance (>= 0)
  void set_tolerances(double rtol, double atol);

  /// The method in use.
  LinearMethod method() const { return _parameters.method; }
  /// Krylov iterations summed over all solves.
  std::int64_t total_iterations() const { return _total_iterations; }
  /// The KSP (for options, monitors and measurements).
  KSP ksp() const { return _ksp; }

private:
  void configure_fieldsplit(const dolfinx::fem::FunctionSpace& W);

  LinearSolverParameters _parameters;
  std::vector<PetscInt> _pressure_dofs; ///< owned pressure dofs (global W indices)
  std::string _prefix;
  KSP _ksp = nullptr;
  std::int64_t _total_iterations = 0;
  std::vector<std::string> _defaults; ///< option names this solver put in the database
};

} // namespace liquepipe
