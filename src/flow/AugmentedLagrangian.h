// liquepipe — exact-yield Bingham Stokes flow around a rigid pipe by the
// augmented Lagrangian method ALG2 (forms/augmented_lagrangian.py): no
// regularisation, rigid plugs with exactly zero strain rate.
#pragma once

#include "flow/FlowProblem.h"
#include "flow/FlowSolver.h"

#include <array>
#include <memory>
#include <optional>
#include <span>
#include <utility>
#include <vector>

namespace liquepipe
{
class NewtonSystem;
class StrainPoints;

/// @brief Bingham flow by ALG2 (Fortin & Glowinski; Saramito's Rheolef):
/// per iteration one Stokes solve with viscosity r (the operator is constant
/// on a mesh: factorised once, one back-substitution per iteration), the
/// pointwise projection of the split strain rate d (zero where the trial
/// stress is below tau_y) and the multiplier (stress) update. Accelerated by
/// a Nesterov extrapolation of (d, multiplier) with restart (fast ADMM).
///
/// The pipe velocity of a coupled solve is found in each iteration from the
/// pipe law and the exact response of the linear Stokes step to a unit pipe
/// velocity (superposition; no extra solve per iteration).
class AugmentedLagrangian : public FlowSolver
{
public:
  /// @pre domain.mesh has P2 (curved) geometry
  AugmentedLagrangian(const meshing::Domain& domain,
                      const FlowParameters& parameters);
  ~AugmentedLagrangian() override;

  FlowMethod method() const override { return FlowMethod::augmented_lagrangian; }

  void set_uniform_rheology(double viscosity, double yield_stress) override;
  dolfinx::fem::Function<double>& viscosity() override
  {
    return *_problem->viscosity;
  }
  dolfinx::fem::Function<double>& yield_stress() override
  {
    return *_problem->yield_stress;
  }
  void set_pipe_velocity(std::array<double, 2> velocity) override;
  /// No regularisation: ignored.
  void set_regularization_parameter(double) override {}
  FlowSolveStats solve() override;
  FlowSolveStats solve_coupled(const PipeVelocityLaw& law) override;
  std::array<double, 2> pipe_velocity() const override { return _U; }
  void scale_velocity(double factor) override;
  void checkpoint() override;
  void restore_checkpoint() override;
  void save_state(io::StateArchive& archive, const std::string& prefix) const override;
  void load_state(const io::StateArchive& archive, const std::string& prefix) override;
  /// Nothing to drop: the factors depend on the mesh and r only (both
  /// restored by load_state), so a fresh factorisation gives the same solves.
  void drop_factorization() override {}
  PipeForce pipe_force() override;
  double dissipation() override;
  void reset() override;
  void set_rest_state(double surface_elevation) override;
  bool has_solution() const override { return _has_solution; }
  void initial_guess_from(const FlowSolver& other) override;
  std::shared_ptr<const dolfinx::fem::Function<double>> velocity_field() const override;
  std::vector<std::shared_ptr<const dolfinx::fem::Function<double>>>
  output_fields() override;
  std::int64_t num_dofs() const override;
  std::shared_ptr<dolfinx::mesh::Mesh> mesh() const override
  {
    return _problem->mesh;
  }
  const FlowParameters& parameters() const override { return _p; }
  bool half_domain() const override { return _problem->half; }

  /// The augmentation r of the current factorisation [Pa s] (0 before any solve).
  double augmentation() const { return _r; }
  /// @brief Largest distance from `centre` of a yielded strain point
  /// (d != 0) [m]; 0 if all is rigid. Collective.
  double yielded_extent(std::array<double, 2> centre) const;
  /// True if every strain-rate node of the cells touching the pipe is rigid
  /// (d = 0 exactly): the pipe is held by an unyielded shell.
  bool pipe_enclosed_by_plug() const;
  /// Enclosed by a plug and |U| <= tolerance * reference_shear_rate * D.
  bool pipe_rigidly_held() const override;

private:
  FlowSolveStats iterate(const std::optional<PipeVelocityLaw>& law);
  void follow_pipe_law(const PipeVelocityLaw& law, std::array<double, 2>& R,
                       std::span<double> x, std::int32_t n_owned);
  std::pair<double, double> project(const std::vector<double>& E, const std::vector<double>& rheo,
                                    const std::vector<double>& l_hat,
                                    const std::vector<double>& d_hat, std::vector<double>& d_new,
                                    std::vector<double>& l_new) const;
  double work_gap(const std::array<double, 2>& R, double floor);
  double extrapolate(double combined, double& alpha, double& c_prev, std::vector<double>& d_hat,
                     std::vector<double>& l_hat, std::vector<double>& d_new,
                     std::vector<double>& l_new);
  /// The residual, operator and LU solver of the Stokes step (a).
  void make_system();
  /// Choose r, assemble and factorise the Stokes operator, unit responses.
  void prepare(const std::optional<PipeVelocityLaw>& law);
  double reference_shear_rate(const std::optional<PipeVelocityLaw>& law) const;

  FlowParameters _p;
  std::unique_ptr<FlowProblem> _problem;
  std::shared_ptr<dolfinx::fem::FunctionSpace> _T3;
  std::shared_ptr<dolfinx::fem::Function<double>> _w, _dw;
  /// d and multiplier as read by the Stokes step (extrapolated when
  /// accelerating), e(u) and (tau_y, eta) at the DG1 nodes.
  std::shared_ptr<dolfinx::fem::Function<double>> _strain_hat, _multiplier_hat;
  /// Current iterates d, multiplier at the strain points, [cell][point][xx, xy, yy].
  std::vector<double> _d, _lam;
  /// The (d, lam) the last Stokes step used (the state's force).
  std::vector<double> _d_step, _lam_step;
  std::unique_ptr<StrainPoints> _points; ///< where d and the multiplier live
  std::shared_ptr<dolfinx::fem::Constant<double>> _r_constant;
  std::shared_ptr<dolfinx::fem::Form<double>> _F, _J, _dissipation, _gravity_power;
  std::shared_ptr<dolfinx::fem::Expression<double>> _strain_rate_expr,
      _rheology_expr, _position_expr;
  std::unique_ptr<NewtonSystem> _system;
  // Per component: A g_i (the operator applied to the rigid mode; A is
  // symmetric, so also the reaction's derivative) and the unit response z_i.
  std::array<std::vector<double>, 2> _column, _unit;
  std::array<std::array<double, 2>, 2> _K{}; // reaction of z_j on component i
  double _r = 0;
  /// A restart: factorise with the r of the run it continues (as that run
  /// would have kept it) unless the automatic r moved by > 3x.
  bool _restored_r = false;
  /// Node positions the operator was factorised on (the mesh moves), and
  /// those of a restarted run's factorisation.
  std::vector<double> _factor_geometry, _restored_geometry;
  bool _factorized = false;
  int _factorizations = 0;
  std::array<double, 2> _U = {0, 0};
  bool _has_solution = false;
  // checkpoint
  std::vector<double> _cp_w, _cp_d, _cp_lam;
  std::array<double, 2> _cp_U = {0, 0};
  bool _cp_has_solution = false;
};

} // namespace liquepipe
