// liquepipe — exact-yield Bingham flow round a rigid pipe in a box, in 3D,
// by the augmented Lagrangian method ALG2 (forms/augmented_lagrangian3d.py;
// issue 38): the 3D twin of AugmentedLagrangian for a prescribed pipe
// velocity.
#pragma once

#include "flow/BoxFlow.h"

#include <array>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

namespace liquepipe
{
class StrainPoints;

/// @brief Bingham flow in a box by ALG2 (Fortin & Glowinski 1983): per
/// iteration one Stokes solve with the constant viscosity r, the pointwise
/// projection of the split strain rate d (zero where the trial stress is
/// below tau_y: rigid plugs exactly) and the multiplier update, with the
/// fast-ADMM (Nesterov) extrapolation of AugmentedLagrangian.
///
/// The Stokes operator depends on the mesh and r only: it is assembled and
/// factorised (direct) or its block preconditioner built (iterative) once,
/// and kept while the automatic r stays within 3x of it (the rheology of a
/// run grows with p'(t)); each iteration is then one back-substitution or
/// one preconditioned FGMRES solve. The converged state (u, p, d, lam) is
/// the next solve's start (warm_start).
class AugmentedLagrangian3D : public BoxFlow
{
public:
  /// @param[in] domain the box (meshing::build_box)
  /// @param[in] parameters validated here (the augmented block is used)
  AugmentedLagrangian3D(const meshing::BoxDomain& domain, const Flow3DParameters& parameters);
  ~AugmentedLagrangian3D() override;

  /// @brief Iterate to the tolerances of parameters().augmented; throws
  /// std::runtime_error naming augmented_lagrangian.max_iterations if they
  /// are not met.
  Flow3DStats solve() override;
  /// Dissipation of the split strain rate, int tau_y gd + eta gd^2 [W].
  double dissipation() const override;
  /// The augmentation r of the operator in use [Pa s] (0 before a solve).
  double augmentation() const { return _r; }
  /// Operator builds (factorisations or preconditioner set-ups) so far.
  int operator_builds() const { return _builds; }
  /// The fraction of the strain points that are rigid (d = 0 exactly).
  double rigid_fraction() const;

private:
  void prepare(double gamma_ref);
  Flow3DStats iterate();
  std::pair<double, double> project(const std::vector<double>& E, const std::vector<double>& l_hat,
                                    const std::vector<double>& d_hat, std::vector<double>& d_new,
                                    std::vector<double>& l_new) const;
  double residual(dolfinx::fem::Function<double>& b);
  double work_gap(const std::array<double, 2>& R_modelled, double floor);

  std::unique_ptr<StrainPoints> _points;
  std::shared_ptr<dolfinx::mesh::MeshTags<std::int32_t>> _pipe_cells;
  std::shared_ptr<dolfinx::fem::Function<double>> _strain_hat, _multiplier_hat;
  std::shared_ptr<dolfinx::fem::Constant<double>> _r_constant;
  std::shared_ptr<const dolfinx::fem::Form<double>> _F, _J, _J_precond, _dissipation,
      _gravity_power;
  std::shared_ptr<const dolfinx::fem::Expression<double>> _strain_rate_expr, _rheology_expr;
  std::unique_ptr<dolfinx::la::petsc::Matrix> _A, _P;
  /// d and lam at the strain points, [cell][point][xx yy zz xy xz yz]; and
  /// the (d, lam) the last Stokes step read (the state's force).
  std::vector<double> _d, _lam, _d_step, _lam_step;
  double _r = 0;
  int _builds = 0;
  bool _built = false;
  bool _solved = false;
  double _reference_residual = 0;
};

} // namespace liquepipe
