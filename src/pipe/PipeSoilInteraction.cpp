#include "PipeSoilInteraction.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <sstream>

#include <fmt/format.h>

#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>

namespace liquepipe
{

void InteractionParameters::validate() const
{
  auto require = [](bool ok, const std::string& what)
  {
    if (!ok)
      throw std::invalid_argument("time stepping / coupling: " + what);
  };
  require(end_time > 0, "end_time must be > 0 s");
  require(min_step > 0 and initial_step >= min_step and max_step >= initial_step,
          "need 0 < min_step <= initial_step <= max_step");
  require(fixed_step >= 0, "fixed_step must be >= 0 s");
  require(displacement_tolerance > 0, "displacement_tolerance must be > 0 m");
  require(time_order == 1 or time_order == 2, "order must be 1 or 2");
  // Variable-step BDF2 is zero-stable for step ratios below 1 + sqrt(2).
  require(max_step_growth > 1 and max_step_growth < 2.414,
          "max_step_growth must be in (1, 2.414) (BDF2 stability)");
  require(max_step_failures >= 1, "max_step_failures must be >= 1");
  require(arrest_speed > 0, "arrest_speed must be > 0 m/s");
  require(staggered_max_iterations >= 1, "staggered max iterations must be >= 1");
  require(staggered_tolerance > 0, "staggered tolerance must be > 0");
  require(staggered_relaxation > 0 and staggered_relaxation <= 1,
          "staggered relaxation must be in (0, 1]");
  require(remesh_every >= 0, "remesh_every must be >= 0");
  require(consolidation_start >= 0, "consolidation start must be >= 0 s");
}

std::string InteractionParameters::describe() const
{
  std::ostringstream s;
  s << "Time stepping and coupling (SI):\n  t_end = " << end_time << " s, ";
  if (fixed_step > 0)
    s << "fixed step " << fixed_step << " s";
  else
    s << "adaptive " << (time_order == 2 ? "BDF2" : "backward Euler")
      << ", displacement error " << displacement_tolerance << " m per step, steps "
      << min_step << " .. " << max_step << " s (first " << initial_step << " s)";
  s << "\n  coupling: "
    << (coupling == CouplingScheme::implicit
            ? "implicit (Newton on flow and pipe velocity)"
            : "staggered Dirichlet-Neumann, relaxation "
                  + std::to_string(staggered_relaxation))
    << "; arrest below " << arrest_speed << " m/s\n  initial state: w0 = ("
    << initial_displacement[0] << ", " << initial_displacement[1] << ") m, v0 = ("
    << initial_velocity[0] << ", " << initial_velocity[1]
    << ") m/s, elevation shift " << initial_elevation_shift
    << " m, consolidation time at t = 0: " << consolidation_start << " s";
  if (remesh_every > 0)
    s << "\n  remesh forced every " << remesh_every << " steps";
  return s.str();
}

PipeSoilInteraction::PipeSoilInteraction(
    MPI_Comm comm, const meshing::TankGeometry& tank, const FlowParameters& flow,
    const EnhancedBinghamParameters& rheology, const RigidPipeParameters& pipe,
    std::optional<ConsolidationParameters> consolidation,
    const MeshMotionParameters& motion, const InteractionParameters& parameters)
    : _comm(comm), _tank(tank), _flow_parameters(flow), _rheology(rheology),
      _motion_parameters(motion), _p(parameters), _dt(parameters.initial_step)
{
  _p.validate();
  _motion_parameters.validate();
  rheology.validate();
  if (std::abs(pipe.outer_diameter - tank.pipe_diameter) > 1e-12)
    throw std::invalid_argument("the pipe diameter differs from the mesh's");
  _pipe = std::make_unique<RigidPipe>(
      pipe, std::array<bool, 2>{!tank.half, true}, _p.initial_displacement,
      _p.initial_velocity);
  _pipe->set_max_order(_p.time_order);
  if (consolidation)
    _consolidation = std::make_unique<ConsolidationHistory>(
        MPI_COMM_SELF, *consolidation, _p.consolidation_start);
  build_mesh();
  fill_rheology(0.0);
}

PipeSoilInteraction::~PipeSoilInteraction() = default;

std::array<double, 2> PipeSoilInteraction::pipe_centre() const
{
  const auto& w = _pipe->displacement();
  return {_tank.pipe_x + w[0], _tank.pipe_y + _p.initial_elevation_shift + w[1]};
}

void PipeSoilInteraction::build_mesh()
{
  meshing::TankGeometry g = _tank;
  const auto c = pipe_centre();
  g.pipe_x = c[0];
  g.pipe_y = c[1];
  // Build everything first and swap it in only when all succeeded: a failed
  // regeneration (e.g. the pipe reached the surface) leaves the last mesh,
  // flow and motion intact for the caller's report.
  meshing::Domain domain = meshing::build_tank(_comm, g);
  auto flow = std::make_unique<BinghamStokes>(domain, _flow_parameters);
  flow->set_pipe_velocity(_pipe->velocity());
  auto motion = std::make_unique<MeshMotion>(domain, _motion_parameters);
  auto p_eff = std::make_shared<dolfinx::fem::Function<double>>(
      flow->viscosity().function_space());
  p_eff->name = "p_eff";
  _motion = std::move(motion);
  _flow = std::move(flow);
  _domain = std::move(domain);
  _p_eff = p_eff;
  _w_mesh = _pipe->displacement();
  ++_meshes;
  _steps_on_mesh = 0;
  _just_remeshed = true;
}

void PipeSoilInteraction::prepare_output() { fill_rheology(_t); }

double PipeSoilInteraction::p_eff_at(double z, double t) const
{
  return _consolidation ? _consolidation->mean_effective_stress(z, t) : 0.0;
}

void PipeSoilInteraction::fill_rheology(double t)
{
  if (_consolidation)
    _consolidation->advance_to(t);
  _rheology.fill([&](double z) { return p_eff_at(z, t); }, _tank.height,
                 _flow->viscosity(), _flow->yield_stress(), _p_eff.get());
}

std::array<double, 2> PipeSoilInteraction::buoyancy() const
{
  const double D = _tank.pipe_diameter;
  const double A = std::numbers::pi * D * D / 4;
  return {-_flow_parameters.density * A * _flow_parameters.gravity[0],
          -_flow_parameters.density * A * _flow_parameters.gravity[1]};
}

std::array<double, 2> PipeSoilInteraction::no_soil_equilibrium() const
{
  return _pipe->static_equilibrium(buoyancy());
}

PipeForce PipeSoilInteraction::steady_force(std::array<double, 2> velocity)
{
  _flow->set_pipe_velocity(velocity);
  FlowSolveStats st = _flow->solve();
  if (!st.converged)
    throw StepFailure("steady flow solve failed: " + st.message);
  return _flow->pipe_force();
}

FlowSolveStats PipeSoilInteraction::solve_staggered(const PipeVelocityLaw& law,
                                                    int& iterations)
{
  // Paper Fig. 2: prescribe U, solve the flow, integrate the force, update U
  // from the discrete Eq. (9), repeat. With a fluid drag coefficient c =
  // -dF/dU, an iteration multiplies the error in U by -c/G (G = M/dt + K dt
  // for backward Euler), so it diverges when c > G: light pipes and long
  // (massless: short) steps. No step cutting: the scheme is unstable, not
  // the step too large.
  std::array<double, 2> U = _flow->pipe_velocity();
  FlowSolveStats total;
  double previous_change = std::numeric_limits<double>::infinity();
  int growing = 0;
  for (int k = 1; k <= _p.staggered_max_iterations; ++k)
  {
    iterations = k;
    _flow->set_pipe_velocity(U);
    FlowSolveStats st = _flow->solve();
    total.newton_iterations += st.newton_iterations;
    total.seconds += st.seconds;
    if (!st.converged)
    {
      total.converged = false;
      total.message = "flow solve in staggered iteration " + std::to_string(k)
                      + ": " + st.message;
      return total;
    }
    const auto F = _flow->pipe_force().reaction;
    std::array<double, 2> U_new = U;
    double change = 0, size = 0;
    for (int i = 0; i < 2; ++i)
      if (law.free[i])
      {
        if (!(law.stiffness[i] > 0))
          throw StepFailure("the staggered scheme needs a pipe with mass or a "
                            "spring (M/dt + K dt > 0); use coupling.scheme = "
                            "\"implicit\"");
        const double target = (law.load[i] + F[i]) / law.stiffness[i];
        U_new[i] = U[i] + _p.staggered_relaxation * (target - U[i]);
        change = std::max(change, std::abs(U_new[i] - U[i]));
        size = std::max(size, std::abs(U_new[i]));
      }
    if (!std::isfinite(change))
      throw CouplingDivergence("staggered coupling: non-finite pipe velocity");
    if (change <= _p.staggered_tolerance * std::max(size, _p.arrest_speed))
    {
      _flow->set_pipe_velocity(U_new);
      total.converged = true;
      return total;
    }
    growing = change > previous_change ? growing + 1 : 0;
    if (growing >= 3)
    {
      std::array<double, 2> G = law.stiffness;
      throw CouplingDivergence(fmt::format(
          "staggered coupling diverged at t = {:.6g} s (step {:.3g} s): the pipe "
          "velocity correction grew {} times in a row, to {:.3g} m/s after {} "
          "iterations (amplification ~{:.3g} per iteration). The scheme is "
          "stable only if the pipe's discrete stiffness M/dt + K dt = {:.4g} "
          "N s/m2 exceeds the fluid's drag coefficient dF/dU; use "
          "coupling.scheme = \"implicit\", a heavier pipe or (with mass) a "
          "smaller step",
          _t, _dt, growing, change, k, change / previous_change,
          G[1] > 0 ? G[1] : G[0]));
    }
    previous_change = change;
    U = U_new;
  }
  total.converged = false;
  total.message = "staggered coupling did not converge in "
                  + std::to_string(_p.staggered_max_iterations) + " iterations";
  return total;
}

StepRecord PipeSoilInteraction::step()
{
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  if (finished())
    throw std::logic_error("PipeSoilInteraction::step() called after end_time");
  StepRecord rec;
  const bool fixed = _p.fixed_step > 0;
  const int order_exponent = _pipe->order() + 1;
  int failures = 0, total_newton = 0;
  bool remeshed_in_step = false;
  while (true)
  {
    double dt = fixed ? _p.fixed_step : _dt;
    // Land on end_time exactly without a sliver of a last step.
    const double remaining = _p.end_time - _t;
    if (dt >= remaining)
      dt = remaining;
    else if (!fixed and dt > 0.7 * remaining)
      dt = 0.5 * remaining;
    _dt = dt;

    // Geometry at the predicted position (regenerated when it degrades).
    const auto w_pred = _pipe->predicted_displacement(dt);
    bool remeshed = false;
    if (_p.remesh_every > 0 and _steps_on_mesh >= _p.remesh_every)
    {
      build_mesh();
      remeshed = true;
    }
    auto d = [&](const std::array<double, 2>& w)
    { return std::array<double, 2>{w[0] - _w_mesh[0], w[1] - _w_mesh[1]}; };
    MeshQuality q = _motion->move(d(w_pred));
    if (_motion->needs_remesh(q) and !remeshed)
    {
      build_mesh();
      remeshed = true;
      q = _motion->move(d(w_pred));
    }
    remeshed_in_step = remeshed_in_step or remeshed;
    if (q.inverted)
      throw StepFailure(fmt::format(
          "t = {:.6g} s: the mesh would invert even after regeneration (pipe "
          "displacement step {:.3g} m); the pipe may be leaving the soil",
          _t, std::hypot(w_pred[0] - _pipe->displacement()[0],
                         w_pred[1] - _pipe->displacement()[1])));
    fill_rheology(_t + dt);

    const PipeVelocityLaw law = _pipe->velocity_law(dt);
    _flow->checkpoint();
    // Initial guess: the last flow scaled to the predicted pipe speed.
    {
      const auto v = _pipe->velocity();
      const auto vp = _pipe->predicted_velocity(dt);
      const double s0 = std::hypot(v[0], v[1]), s1 = std::hypot(vp[0], vp[1]);
      if (s0 > 0 and s1 > 0 and !_just_remeshed)
        _flow->scale_velocity(std::clamp(s1 / s0, 0.2, 5.0));
    }
    _just_remeshed = false;
    FlowSolveStats st;
    int coupling_its = 1;
    if (_p.coupling == CouplingScheme::implicit)
      st = _flow->solve_coupled(law);
    else
      st = solve_staggered(law, coupling_its);
    total_newton += st.newton_iterations;
    if (!st.converged)
    {
      _flow->restore_checkpoint();
      if (remeshed)
        _flow->reset();
      ++failures;
      ++rec.rejected;
      if (fixed or failures >= _p.max_step_failures or dt / 4 < _p.min_step)
        throw StepFailure(fmt::format(
            "t = {:.6g} s: the coupled solve failed {} time(s), last with step "
            "{:.3g} s: {}",
            _t, failures, dt, st.message));
      _dt = dt / 4;
      continue;
    }
    const auto v_new = _flow->pipe_velocity();
    const auto w_new = _pipe->displacement_after(dt, v_new);
    const double err = _pipe->error_estimate(dt, w_new);
    const double tol = _p.displacement_tolerance;
    const double factor
        = err > 0 ? 0.9 * std::pow(tol / err, 1.0 / order_exponent) : 1e300;
    if (!fixed and err > tol and dt > _p.min_step * 1.0001)
    {
      // Retry from the last step's flow; on a fresh mesh that is rest, so
      // keep this converged flow as the better guess.
      if (!remeshed)
        _flow->restore_checkpoint();
      ++rec.rejected;
      _dt = std::max(_p.min_step, dt * std::clamp(factor, 0.2, 0.9));
      continue;
    }

    // Accept.
    _pipe->accept(dt, v_new);
    _t += dt;
    ++_step;
    ++_steps_on_mesh;
    // The force of the solve (on the mesh it was solved on), then the mesh
    // to the accepted pipe position (for output and the next step; it moves
    // by at most the step's error). The rheology fields follow the nodes
    // only when needed: the next step refills them, prepare_output() too.
    const auto F = _flow->pipe_force();
    q = _motion->move(d(_pipe->displacement()));
    if (!fixed)
      _dt = std::min(_p.max_step,
                     dt * std::clamp(factor, 0.5, _p.max_step_growth));
    rec.step = _step;
    rec.t = _t;
    rec.dt = dt;
    rec.w = _pipe->displacement();
    rec.v = _pipe->velocity();
    rec.F_fluid = F.reaction;
    rec.F_struct = _pipe->structural_force();
    const double z_pipe = _tank.height - pipe_centre()[1];
    rec.p_eff_pipe = p_eff_at(z_pipe, _t);
    rec.tau_y_pipe = _rheology.yield_stress(rec.p_eff_pipe);
    rec.eta_pipe = _rheology.viscosity(rec.p_eff_pipe);
    rec.newton_iterations = st.newton_iterations;
    rec.total_newton_iterations = total_newton;
    rec.coupling_iterations = coupling_its;
    rec.remeshed = remeshed_in_step;
    rec.mesh_quality = q.worst();
    rec.error_estimate = err;
    const double speed = std::hypot(rec.v[0], rec.v[1]);
    rec.arrested = speed < _p.arrest_speed;
    if (rec.arrested and _arrest_time < 0)
      _arrest_time = _t;
    else if (!rec.arrested)
      _arrest_time = -1;
    _total_newton += total_newton;
    if (_consolidation)
      _consolidation->discard_before(_t);
    rec.wall_time = std::chrono::duration<double>(clock::now() - t0).count();
    return rec;
  }
}

} // namespace liquepipe
