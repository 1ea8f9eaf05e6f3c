#include "consolidation/ConsolidationSolver.h"

#include "common/Clock.h"
#include "common/NewtonSystem.h"
#include "common/fem_names.h"
#include "common/petsc_check.h"
#include "format/StateArchive.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <sstream>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/Constant.h>
#include <dolfinx/fem/DirichletBC.h>
#include <dolfinx/fem/Expression.h>
#include <dolfinx/fem/Form.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/fem/petsc.h>
#include <dolfinx/fem/utils.h>
#include <dolfinx/la/Vector.h>
#include <dolfinx/mesh/Mesh.h>

namespace liquepipe
{

ConsolidationSolver::ConsolidationSolver(MPI_Comm comm, const ConsolidationParameters& parameters)
    : _p(parameters), _comm(comm), _next_dt(parameters.initial_step)
{
  _p.validate();
}

ConsolidationSolver::~ConsolidationSolver() = default;

void ConsolidationSolver::create_functions(std::shared_ptr<FunctionSpace> V,
                                           std::shared_ptr<FunctionSpace> psi_space)
{
  _V = V;
  if (!psi_space)
    psi_space = V;
  _u = std::make_shared<Function<T>>(_V);
  _u->name = "u_e";
  _u_previous = std::make_shared<Function<T>>(_V);
  _u_initial = std::make_shared<Function<T>>(_V);
  _du = std::make_shared<Function<T>>(_V);
  _u_older = std::make_shared<Function<T>>(_V);
  _psi_previous = std::make_shared<Function<T>>(psi_space);
  _psi_initial = std::make_shared<Function<T>>(psi_space);
}

std::map<std::string, double> law_values(const ConsolidationParameters& p)
{
  // A constant stiffness is Eq. (14) with alpha = 0, chi = E/sigma_ref.
  const bool janbu = p.stiffness_law == StiffnessLaw::janbu;
  const double chi = janbu ? p.chi : p.oedometer_stiffness / p.reference_stress;
  const double alpha = janbu ? p.alpha : 0.0;

  // Constant factors of Psi(s) = int_0^s ds'/E_oed(max(s', floor)).
  const double floor = p.sigma_v_eff_floor, sref = p.reference_stress;
  const double E_floor = chi * sref * std::pow(floor / sref, alpha);
  const bool log_branch = std::abs(1.0 - alpha) < 1e-12;
  return {{"gamma_sat", p.unit_weight_saturated},
          {"gamma_w", p.unit_weight_water},
          {"e_initial", p.initial_void_ratio},
          {"permeability_law", p.permeability_law == PermeabilityLaw::constant ? 1.0 : 0.0},
          {"C_T", p.C_T},
          {"permeability_constant", p.permeability},
          {"chi", chi},
          {"alpha", alpha},
          {"sigma_ref", p.reference_stress},
          {"sigma_floor", floor},
          {"compliance_floor", 1.0 / E_floor},
          {"compliance_coefficient", std::pow(sref, alpha - 1.0) / chi},
          {"floor_power", std::pow(floor, 1.0 - alpha)},
          {"inverse_one_minus_alpha", log_branch ? 0.0 : 1.0 / (1.0 - alpha)},
          {"log_branch", log_branch ? 1.0 : 0.0}};
}

CompressionCurve::CompressionCurve(const ConsolidationParameters& soil)
{
  const auto v = law_values(soil);
  _floor = v.at("sigma_floor");
  _compliance_floor = v.at("compliance_floor");
  _coefficient = v.at("compliance_coefficient");
  _floor_power = v.at("floor_power");
  _one_minus_alpha = 1.0 - v.at("alpha");
  _log_branch = v.at("log_branch") == 1.0;
}

double CompressionCurve::strain(double s) const
{
  // (as compliance_integral_of in forms/consolidation_laws.py)
  if (s <= _floor)
    return s * _compliance_floor;
  const double power = _log_branch ? std::log(s / _floor)
                                   : (std::pow(s, _one_minus_alpha) - _floor_power) / _one_minus_alpha;
  return _floor * _compliance_floor + _coefficient * power;
}

double CompressionCurve::stress(double psi) const
{
  const double at_floor = _floor * _compliance_floor;
  if (psi <= at_floor)
    return psi / _compliance_floor;
  const double q = (psi - at_floor) / _coefficient;
  if (_log_branch)
    return std::min(_floor * std::exp(std::min(q, 700.0)), std::numeric_limits<double>::max());
  // s^(1 - alpha) = floor^(1 - alpha) + (1 - alpha) q; for alpha > 1 its
  // right side reaches 0 at the curve's bound (s -> infinity).
  const double base = _floor_power + _one_minus_alpha * q;
  if (!(base > 0))
    return std::numeric_limits<double>::max();
  const double s = std::pow(base, 1.0 / _one_minus_alpha);
  return std::isfinite(s) ? s : std::numeric_limits<double>::max();
}

ConsolidationSolver::Constants ConsolidationSolver::law_constants()
{
  Constants c;
  _dt = std::make_shared<Constant<T>>(_next_dt);
  c.emplace("dt", _dt);
  for (auto& [name, value] : law_values(_p))
    c.emplace(name, std::make_shared<const Constant<T>>(value));
  return c;
}

ConsolidationSolver::Coefficients ConsolidationSolver::law_coefficients() const
{
  return {{"u", _u}, {"u_initial", _u_initial}, {"psi_previous", _psi_previous},
          {"psi_initial", _psi_initial}};
}

void ConsolidationSolver::set_up(std::shared_ptr<const dolfinx::fem::Form<T>> F,
                                 std::shared_ptr<const dolfinx::fem::Form<T>> J,
                                 const std::vector<std::int32_t>& drained,
                                 const ufcx_expression& psi, const Coefficients& coefficients,
                                 const Constants& constants)
{
  _bcs = {std::make_shared<const dolfinx::fem::DirichletBC<T>>(T(0), drained, _V)};
  // Linear algebra: PETSc's own LU is fastest in serial (the 1D system is
  // tridiagonal, the 2D one small), MUMPS in parallel.
  int size;
  MPI_Comm_size(_comm, &size);
  _system = std::make_unique<NewtonSystem>(F, J, _bcs, _du, "consolidation_",
                                           size > 1 ? MATSOLVERMUMPS : MATSOLVERPETSC);
  petsc_check(KSPSetFromOptions(_system->ksp()), "KSPSetFromOptions");

  // Nodal compliance integral at t = 0 (u = u_initial now).
  _psi_expression = std::make_shared<dolfinx::fem::Expression<T>>(
      dolfinx::fem::create_expression<T>(psi, coefficients, constants, _mesh));
  _psi_initial->interpolate(*_psi_expression);
  _psi_initial->x()->scatter_fwd();
  std::copy(_psi_initial->x()->array().begin(), _psi_initial->x()->array().end(),
            _psi_previous->x()->mutable_array().begin());
}

void ConsolidationSolver::add_output_field(const ufcx_expression& expression, const char* name,
                                           const Coefficients& coefficients,
                                           const Constants& constants)
{
  _expressions.push_back(std::make_shared<dolfinx::fem::Expression<T>>(
      dolfinx::fem::create_expression<T>(expression, coefficients, constants, _mesh)));
  _fields.push_back(std::make_shared<Function<T>>(_V));
  _fields.back()->name = name;
}

void ConsolidationSolver::update_output_fields()
{
  for (std::size_t i = 0; i < _expressions.size(); ++i)
  {
    _fields[i]->interpolate(*_expressions[i]);
    _fields[i]->x()->scatter_fwd();
  }
}

std::int64_t ConsolidationSolver::num_dofs() const
{
  return _V->dofmap()->index_map->size_global();
}

void ConsolidationSolver::save_stepping(io::StateArchive& a, const std::string& prefix) const
{
  a.put(prefix + "u", _u->x()->array());
  a.put(prefix + "u_previous", _u_previous->x()->array());
  a.put(prefix + "u_older", _u_older->x()->array());
  a.put(prefix + "psi_previous", _psi_previous->x()->array());
  a.put(prefix + "controller", std::vector<double>{_time, _next_dt, _previous_step});
  a.put(prefix + "unmeasured_steps", std::vector<double>{double(_unmeasured_steps)});
}

void ConsolidationSolver::load_stepping(const io::StateArchive& a, const std::string& prefix)
{
  auto load = [&](const char* name, Function<T>& f)
  {
    const auto& v = a.array(prefix + name, f.x()->array().size());
    std::copy(v.begin(), v.end(), f.x()->mutable_array().begin());
  };
  load("u", *_u);
  load("u_previous", *_u_previous);
  load("u_older", *_u_older);
  load("psi_previous", *_psi_previous);
  const auto& c = a.array(prefix + "controller", 3);
  _time = c[0];
  _next_dt = c[1];
  _previous_step = c[2];
  // (Absent in checkpoints written before the error control restarted.)
  _unmeasured_steps
      = a.has(prefix + "unmeasured_steps") ? int(a.array(prefix + "unmeasured_steps", 1)[0]) : 0;
}

void ConsolidationSolver::compliance_integral_of(const Function<T>& u, Function<T>& psi)
{
  // The compiled expression reads the coefficient u (= _u).
  std::vector<T> kept(_u->x()->array().begin(), _u->x()->array().end());
  std::copy(u.x()->array().begin(), u.x()->array().end(), _u->x()->mutable_array().begin());
  psi.interpolate(*_psi_expression);
  psi.x()->scatter_fwd();
  std::copy(kept.begin(), kept.end(), _u->x()->mutable_array().begin());
}

void ConsolidationSolver::continue_clock_from(const ConsolidationSolver& other)
{
  _time = other._time;
  _next_dt = other._next_dt;
  _previous_step = other._previous_step;
  _unmeasured_steps = other._unmeasured_steps;
}

int ConsolidationSolver::try_step(double dt, double& max_change,
                                double& error_estimate)
{
  _dt->value = {dt};
  std::span<T> u = _u->x()->mutable_array();
  std::span<const T> u_prev = _u_previous->x()->array();
  const std::int32_t n_owned = _V->dofmap()->index_map->size_local();
  const double tol = _p.newton_tolerance * _p.buoyant_unit_weight()
                     * _p.layer_thickness;

  // Predictor: linear extrapolation of the last accepted step (the
  // consolidation front moves steadily), a better Newton start than u_n.
  const bool measured = _previous_step > 0 and _unmeasured_steps == 0;
  if (measured)
  {
    const double w = dt / _previous_step;
    std::span<const T> u_old = _u_older->x()->array();
    for (std::size_t i = 0; i < u.size(); ++i)
      u[i] = u_prev[i] + w * (u_prev[i] - u_old[i]);
  }
  double previous_increment = 0;
  for (int it = 1; it <= _p.newton_max_iterations; ++it)
  {
    // Residual with the Dirichlet rows set to (u - 0), so that u -= dx
    // imposes the drained top exactly.
    const auto t0 = Clock::now();
    _system->assemble_residual();
    _system->apply_boundary_conditions(std::span<const T>(u.data(), u.size()));
    // The second iteration keeps the first's Jacobian and factorisation (a
    // chord step): the predictor is within ~the local error of the solution,
    // so the Jacobian hardly changes, and the increment still shrinks by
    // orders of magnitude (the convergence test below predicts the next
    // increment for linear as for quadratic rates). From the third on, Newton.
    if (it != 2)
      _system->assemble_jacobian();
    const auto t1 = Clock::now();
    const KSPConvergedReason reason = _system->solve();
    _timings.assembly += std::chrono::duration<double>(t1 - t0).count();
    _timings.linear_solve += seconds_since(t1);

    std::span<const T> dx = _du->x()->array();
    double local[2] = {0.0, 0.0}; // max |dx|, NaN flag
    for (std::int32_t i = 0; i < n_owned; ++i)
    {
      u[i] -= dx[i];
      local[0] = std::max(local[0], std::abs(dx[i]));
      if (!std::isfinite(u[i]))
        local[1] = 1.0;
    }
    if (reason < 0)
      local[1] = 1.0;
    double global[2];
    MPI_Allreduce(local, global, 2, MPI_DOUBLE, MPI_MAX, _comm);
    _u->x()->scatter_fwd();
    if (global[1] > 0)
      break; // NaN or failed linear solve: reject the step
    // Converged when the increment is below tolerance, or when quadratic
    // convergence predicts the next one to be (|dx_k|^2/|dx_{k-1}| <= tol).
    const bool predicted = it > 1 and global[0] < 0.1 * previous_increment
                           and global[0] * global[0] / previous_increment <= tol;
    previous_increment = global[0];
    if (global[0] <= tol or predicted)
    {
      // Change per step, and the local error of backward Euler estimated by
      // the distance to the linear predictor: u - u_pred ~ dt^2 u''; the
      // local error is half of it.
      double local_max[2] = {0.0, 0.0};
      const double w = measured ? dt / _previous_step : 0.0;
      std::span<const T> u_old = _u_older->x()->array();
      for (std::int32_t i = 0; i < n_owned; ++i)
      {
        local_max[0] = std::max(local_max[0], std::abs(u[i] - u_prev[i]));
        if (measured)
        {
          const double u_pred = u_prev[i] + w * (u_prev[i] - u_old[i]);
          local_max[1] = std::max(local_max[1], 0.5 * std::abs(u[i] - u_pred));
        }
      }
      double global_max[2];
      MPI_Allreduce(local_max, global_max, 2, MPI_DOUBLE, MPI_MAX, _comm);
      max_change = global_max[0];
      error_estimate = global_max[1];
      return it;
    }
  }

  // Failure: restore the last accepted state.
  std::copy(u_prev.begin(), u_prev.end(), u.begin());
  return -1;
}

AdvanceStats ConsolidationSolver::advance_to(double t_end)
{
  AdvanceStats stats;
  while (_time < t_end)
  {
    AdvanceStats s = advance_one_step(t_end);
    stats.steps += s.steps;
    stats.rejected += s.rejected;
    stats.newton_iterations += s.newton_iterations;
    stats.last_step = s.last_step;
  }
  return stats;
}

void ConsolidationSolver::hold_until(double t)
{
  assert(t >= _time);
  _time = std::max(_time, t);
}

AdvanceStats ConsolidationSolver::advance_or_hold(double t, const std::string& what,
                                                  int max_steps,
                                                  const std::function<void()>& after_step)
{
  AdvanceStats stats;
  for (int steps = 0; _time < t; ++steps)
  {
    if (fully_reconsolidated())
    {
      hold_until(t);
      break;
    }
    if (steps == max_steps)
    {
      std::ostringstream m;
      m << what << " = " << t << " s: the re-consolidation is still under way after "
        << max_steps << " steps (t = " << _time << " s, max u_e = "
        << max_excess_pore_pressure()
        << " Pa); choose an earlier time or a larger consolidation_time.max_step";
      throw ConsolidationError(m.str());
    }
    const AdvanceStats s = advance_one_step(t);
    stats.steps += s.steps;
    stats.rejected += s.rejected;
    stats.newton_iterations += s.newton_iterations;
    stats.last_step = s.last_step;
    if (after_step)
      after_step();
  }
  return stats;
}

AdvanceStats ConsolidationSolver::advance_one_step(double t_end)
{
  assert(t_end >= _time);
  AdvanceStats stats;
  const double u_ref = _p.buoyant_unit_weight() * _p.layer_thickness;
  int failures = 0;
  while (_time < t_end)
  {
    const double remaining = t_end - _time;
    double dt = std::min(_next_dt, remaining);
    // Avoid a sliver step before the output time.
    if (remaining - dt < 0.2 * dt)
      dt = remaining;
    const bool clipped = dt < _next_dt;

    double max_change = 0, error_estimate = 0;
    const int its = try_step(dt, max_change, error_estimate);
    // Two step-size criteria, as ratios to their targets: the local
    // truncation error (~dt^2) and, as a cap, the change of u_e per step (~dt).
    const double ratio_change = max_change / (_p.target_change * u_ref);
    const double ratio_error = error_estimate / (_p.time_tolerance * u_ref);
    const double shrink = std::max(ratio_change, std::sqrt(ratio_error));
    const bool accept = its > 0 and shrink <= 2.0;
    stats.newton_iterations += its > 0 ? its : _p.newton_max_iterations;
    if (!accept)
    {
      if (its > 0) // converged but too large a change: restore, retry smaller
        std::copy(_u_previous->x()->array().begin(),
                  _u_previous->x()->array().end(),
                  _u->x()->mutable_array().begin());
      ++failures;
      ++stats.rejected;
      _next_dt = its < 0 ? 0.25 * dt : dt * std::max(0.1, 0.8 / shrink);
      if (failures > _p.max_step_failures or _next_dt < _p.min_step)
      {
        std::ostringstream s;
        s << "re-consolidation: time stepping failed at t = " << _time
          << " s after " << failures << " consecutive rejected steps (last dt = "
          << dt << " s, "
          << (its < 0 ? "Newton did not converge in "
                            + std::to_string(_p.newton_max_iterations)
                            + " iterations or produced a non-finite value"
                      : "change per step too large")
          << "); max u_e = " << max_excess_pore_pressure()
          << " Pa. Try a smaller consolidation_time.initial_step or "
             "target_change, more newton_max_iterations, or a larger "
             "stiffness.sigma_v_eff_floor.";
        throw ConsolidationError(s.str());
      }
      continue;
    }

    // Accepted: a step that lands on t_end is exact.
    _time = (dt == remaining) ? t_end : _time + dt;
    ++stats.steps;
    stats.last_step = dt;
    step_accepted(dt);
    std::copy(_u_previous->x()->array().begin(), _u_previous->x()->array().end(),
              _u_older->x()->mutable_array().begin());
    std::copy(_u->x()->array().begin(), _u->x()->array().end(),
              _u_previous->x()->mutable_array().begin());
    _psi_previous->interpolate(*_psi_expression);
    _psi_previous->x()->scatter_fwd();
    _previous_step = dt;

    // Grow after an easy Newton solve, and size the step so that the local
    // error and the change per step approach their targets (accuracy control).
    // (An unmeasured step keeps the last measured size: no growth.)
    double factor = its <= _p.newton_fast_iterations and _unmeasured_steps == 0
                        ? _p.step_growth
                        : 1.0;
    _unmeasured_steps = std::max(0, _unmeasured_steps - 1);
    if (shrink > 0)
      factor = std::min(factor, 0.9 / shrink);
    factor = std::max(factor, 0.2);
    double proposal = dt * factor;
    if (clipped)
      proposal = std::max(proposal, _next_dt);
    _next_dt = std::clamp(proposal, _p.min_step, _p.max_step);
    break;
  }
  return stats;
}

} // namespace liquepipe
