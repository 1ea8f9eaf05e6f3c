// liquepipe — the linear algebra of a Newton iteration on dolfinx forms.
#pragma once

#include "common/dolfinx_fwd.h"

#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <petscksp.h>


namespace liquepipe
{

/// @brief Residual vector, Jacobian matrix and linear solver of a Newton
/// iteration `J dx = F(x)`, `x <- x - dx`, on a residual form F and its
/// Jacobian J (shared by the consolidation and flow solvers).
///
/// The residual lives in a ghosted array (owned values first) wrapped by a
/// PETSc Vec; the matrix keeps its sparsity, so the factorisation's symbolic
/// analysis is reused from one solve to the next. The KSP is created with
/// the given options prefix and LU; its owner may reconfigure it (ksp()).
class NewtonSystem
{
public:
  /// @param[in] F residual form (rank 1)
  /// @param[in] J Jacobian form (rank 2)
  /// @param[in] bcs Dirichlet conditions of the unknown
  /// @param[in] increment function receiving dx (same space as the unknown)
  /// @param[in] prefix PETSc options prefix of the KSP (e.g. "flow_")
  /// @param[in] lu_package LU package (e.g. "mumps", "petsc")
  NewtonSystem(std::shared_ptr<const dolfinx::fem::Form<double>> F,
               std::shared_ptr<const dolfinx::fem::Form<double>> J,
               std::vector<std::shared_ptr<const dolfinx::fem::DirichletBC<double>>> bcs,
               std::shared_ptr<dolfinx::fem::Function<double>> increment,
               const std::string& prefix, const std::string& lu_package);
  ~NewtonSystem();
  NewtonSystem(const NewtonSystem&) = delete;
  NewtonSystem& operator=(const NewtonSystem&) = delete;

  /// @brief Assemble F at the current coefficients, ghost contributions
  /// summed into their owners; no boundary conditions. Collective.
  void assemble_residual();

  /// @brief Set the Dirichlet rows of the residual to x - g, so that
  /// x <- x - dx imposes the boundary values.
  /// @param[in] x the current iterate (owned and ghost values)
  void apply_boundary_conditions(std::span<const double> x);

  /// @brief Use another Jacobian form of the same sparsity (e.g. an
  /// approximate linearisation); the factorisation's symbolic analysis is kept.
  void set_jacobian(std::shared_ptr<const dolfinx::fem::Form<double>> J) { _J = std::move(J); }

  /// @brief Assemble J with identity rows/columns at the Dirichlet dofs.
  void assemble_jacobian();

  /// @brief Solve J dx = residual into the increment function.
  /// @return the KSP's converged reason (negative on failure)
  KSPConvergedReason solve();

  /// @brief Solve J x = b with the operator (and factorisation) of the last
  /// solve() for another right-hand side (owned values are used).
  /// @pre solve() was called after the last assemble_jacobian()
  KSPConvergedReason solve_again(dolfinx::fem::Function<double>& b,
                                 dolfinx::fem::Function<double>& x);

  /// The residual values (owned first, then ghosts).
  std::span<double> residual() { return _residual; }
  /// Number of owned entries of the residual.
  std::int32_t num_owned() const { return _num_owned; }
  /// The linear solver (to reconfigure, e.g. GMRES with lagged factors).
  KSP ksp() const { return _ksp; }
  /// The Jacobian matrix as last assembled.
  Mat jacobian() const;
  /// @brief Add the element matrices straight into the AIJ value array
  /// (on one rank: the default) or through PETSc's MatSetValuesLocal. The
  /// two give the same matrix; the switch is for tests and measurements.
  void set_direct_insertion(bool on) { _direct = on and _direct_possible; }
  /// @brief Factorise J as L D L^T (MUMPS's symmetric indefinite
  /// factorisation) instead of LU: less factorisation time on the flow
  /// Jacobians, the same iterates to round-off (demos/drag/README.md,
  /// issue 22's item 5). Other LU
  /// packages keep LU. Call before the first solve; PETSC_OPTIONS win.
  /// @param[in] iterative_scaling MUMPS's symmetric iterative scaling at
  /// every factorisation (ICNTL(8) = 7), for badly scaled matrices (Newton
  /// Jacobians: the interior point's tangents ~ s/t in the plugs, the
  /// regularised viscosity up to tau_y m; with MUMPS's automatic choice the
  /// interior point's rigid-plastic limit stalled and a regularised coupled
  /// solve at m = 1e6 s failed); else the automatic choice (ALG2's fixed
  /// operator, where 7 would only cost time).
  /// @pre J is symmetric. Checked at the first solve (relative to the
  /// largest row sum, 1e-10): an unsymmetric J switches back to LU with a
  /// warning, so a wrong flag costs time, never results.
  void use_symmetric_factorization(bool iterative_scaling = false);
  /// Whether the factorisation is L D L^T (after the first solve's check).
  bool symmetric_factorization() const { return _symmetric; }

private:
  std::shared_ptr<const dolfinx::fem::Form<double>> _F, _J;
  std::vector<std::shared_ptr<const dolfinx::fem::DirichletBC<double>>> _bcs;
  std::shared_ptr<dolfinx::fem::Function<double>> _increment;
  std::vector<double> _residual;
  std::int32_t _num_owned;
  std::unique_ptr<dolfinx::la::petsc::Matrix> _A;
  // Serial fast path of assemble_jacobian(): for each Jacobian form, the
  // position in the AIJ value array of every entry the assembler adds, in
  // its (fixed) order of cells. Built on the first assembly of that form.
  bool _direct = false, _direct_possible = false;
  std::int64_t _nonzeros = 0;
  std::map<const dolfinx::fem::Form<double>*, std::vector<std::int32_t>> _positions;
  const std::vector<std::int32_t>& positions_of(const dolfinx::fem::Form<double>& J);
  std::string _lu_package;
  bool _symmetric = false, _symmetry_checked = false, _iterative_scaling = false;
  void check_symmetry();
  // The MUMPS factor matrix configured last (configure_factorization).
  Mat _configured_factor = nullptr;
  void configure_factorization();
  Vec _b = nullptr, _dx = nullptr;
  KSP _ksp = nullptr;
};

} // namespace liquepipe
