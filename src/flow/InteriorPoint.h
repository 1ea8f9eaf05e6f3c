// liquepipe — exact-yield Bingham Stokes flow around a rigid pipe as a
// second-order cone program, solved by a primal–dual interior-point method
// (forms/interior_point.py; issue 22): no regularisation, rigid plugs, and
// Newton-like convergence, each iteration one assembly and one sparse LU
// solve of the size of the regularised Newton Jacobian.
#pragma once

#include "flow/FlowProblem.h"
#include "flow/FlowSolver.h"

#include <array>
#include <memory>
#include <vector>

namespace liquepipe
{
class NewtonSystem;
class StrainPoints;

/// @brief Bingham flow by a primal–dual interior-point method on the cone
/// program of the Bingham dissipation (Bleyer 2018, without Mosek).
///
/// At each of the three quadrature points q of a cell: the strain rate
/// d_q = (D_xx, sqrt 2 D_xy, D_yy), a cone variable t_q >= |d_q| and the
/// dual y_q, |y_q| <= s_q = sqrt 2 tau_y (the yield part of the deviatoric
/// stress, 2 eta D + Y). The central path t_q s_q - d_q.y_q = mu,
/// t_q y_q = s_q d_q is followed by Mehrotra's predictor–corrector: per
/// iteration one Jacobian (tangent W_q eliminated point by point), one LU
/// factorisation and two back-substitutions. Where the method converges,
/// d_q = 0 exactly where |y_q| < s_q: true plugs.
///
/// A free pipe (solve_coupled) is bordered as in ALG2: the pipe law is
/// solved with the unit responses of the factorised operator (two extra
/// back-substitutions per iteration).
class InteriorPoint : public FlowSolver
{
public:
  /// @pre domain.mesh has P2 (curved) geometry
  InteriorPoint(const meshing::Domain& domain, const FlowParameters& parameters);
  ~InteriorPoint() override;

  FlowMethod method() const override { return FlowMethod::interior_point; }

  void set_uniform_rheology(double viscosity, double yield_stress) override;
  dolfinx::fem::Function<double>& viscosity() override { return *_problem->viscosity; }
  dolfinx::fem::Function<double>& yield_stress() override { return *_problem->yield_stress; }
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
  void drop_factorization() override {}
  PipeForce pipe_force() override;
  double dissipation() override;
  void reset() override;
  void set_rest_state(double surface_elevation) override;
  bool has_solution() const override { return _has_solution; }
  /// |U| <= rigid_tolerance x reference_shear_rate x D (interior_point.*)
  /// and the cells touching the pipe rigid: held by an unyielded shell.
  bool pipe_rigidly_held() const override;
  void initial_guess_from(const FlowSolver& other) override;
  /// Another method's velocity (the cones start cold).
  bool guesses_from_other_methods() const override { return true; }
  std::shared_ptr<const dolfinx::fem::Function<double>> velocity_field() const override;
  std::vector<std::shared_ptr<const dolfinx::fem::Function<double>>>
  output_fields() override;
  std::int64_t num_dofs() const override;
  std::shared_ptr<dolfinx::mesh::Mesh> mesh() const override { return _problem->mesh; }
  const FlowParameters& parameters() const override { return _p; }
  bool half_domain() const override { return _problem->half; }

  /// @brief Largest distance from `centre` of a yielded point (|y_q| not
  /// strictly below s_q: |d_q| above `rigid` x the largest |d|) [m].
  /// Collective.
  double yielded_extent(std::array<double, 2> centre, double rigid = 1e-6) const;

private:
  /// The interior-point iteration; `law` (a free pipe) or nullptr.
  FlowSolveStats iterate(const PipeVelocityLaw* law);
  /// One solve's steps and the state they share (InteriorPoint.cpp).
  struct Solve;
  void stokes_start();
  /// Columns J g_i, unit responses z_i and their reactions K (free pipe).
  void unit_responses();
  /// After a stall (a step of no length or not finite; the iterate the last
  /// finite one): converged with a warning at the round-off floor, else the
  /// failure's message. Both name interior_point.tolerance.
  void judge_stall(FlowSolveStats& stats, double infeasibility, double alpha);
  /// Weighted sums over this rank's owned cells' points, summed over ranks.
  double owned_sum(const std::vector<double>& per_point) const;

  FlowParameters _p;
  InteriorPointParameters _m;
  std::unique_ptr<FlowProblem> _problem;
  std::shared_ptr<dolfinx::fem::FunctionSpace> _T3, _T9;
  std::shared_ptr<dolfinx::fem::Function<double>> _w, _dw, _yield_part, _tangent;
  std::shared_ptr<dolfinx::fem::Form<double>> _F, _J, _J_mode, _dissipation;
  std::shared_ptr<dolfinx::fem::Function<double>> _mode;
  // Free pipe: per component J g_i, the unit response z_i, and K_ij the
  // reaction i of z_j.
  std::array<std::vector<double>, 2> _column, _unit;
  std::array<std::array<double, 2>, 2> _K{};
  std::shared_ptr<dolfinx::fem::Expression<double>> _strain_expr, _increment_strain_expr,
      _cone_expr, _position_expr;
  std::unique_ptr<NewtonSystem> _system;
  std::unique_ptr<StrainPoints> _points; ///< where t and y live
  std::int32_t _num_cells = 0, _num_owned_cells = 0;
  /// Per cone point: t, y (3) — the interior-point state.
  std::vector<double> _t, _y;
  std::array<double, 2> _U = {0, 0};
  bool _has_solution = false;
  /// Whether _w holds a flow field (else the boundary values alone: the
  /// Stokes start, from rest)
  bool _velocity_guess = false;
  /// Yield stresses (as sqrt 2 tau_y) at or below this were dropped by the
  /// last solve (viscous points, no cone): output_fields marks them yielded.
  double _s_floor = 0;
  bool _stall_reported = false; ///< a stall's warning was logged (once per solver)
  /// The iterate of the last solve at which its gap first fell below
  /// warm_start_gap x the dissipation (w, t, y): the next warm start's point.
  std::vector<double> _kept_w, _kept_t, _kept_y;
  bool _has_kept = false; ///< (the same on every rank, even one without points)
  void forget_kept_iterate();
  std::vector<double> _cp_w, _cp_t, _cp_y;
  std::array<std::vector<double>, 3> _cp_kept;
  std::array<double, 2> _cp_U = {0, 0};
  bool _cp_valid = false, _cp_has_kept = false;
  bool _cp_has_solution = false;
  bool _cp_velocity_guess = false;
};

} // namespace liquepipe
