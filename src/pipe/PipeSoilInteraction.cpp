#include "pipe/PipeSoilInteraction.h"

#include "common/Log.h"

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
  require(consolidation_start >= 0, "consolidation start must be >= 0 s");
  require(travel_per_step > 0, "travel_per_step must be > 0 (pipe element sizes)");
  require(rheology_change > 0, "rheology_change must be > 0");
  pipe_motion.validate();
  mesh_policy.validate();
  if (mesh_policy.frame == MeshFrame::fixed_mesh
      and !(pipe_motion.prescribed(1) and pipe_motion.velocity[1].is_rest()))
    require(false, "a fixed mesh needs a pipe at constant depth (y prescribed at "
                   "rest): the rheology varies with depth");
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
  if (pipe_motion.prescribed_motion())
    s << "\n  prescribed motion: steps land on the velocity table's times; the "
         "stress scale tau_y + eta U/D at the pipe changes by <= "
      << 100 * rheology_change << " % per step"
      << (mesh_policy.frame == MeshFrame::ale
              ? "; the pipe moves <= " + fmt::format("{:g}", travel_per_step)
                    + " pipe element size(s) per step"
              : "");
  s << "\n" << pipe_motion.describe() << "\n" << mesh_policy.describe();
  return s.str();
}

PipeSoilInteraction::PipeSoilInteraction(MPI_Comm comm, const PipeSoilParameters& parameters)
    : _comm(comm), _tank(parameters.tank), _flow_parameters(parameters.flow),
      _rheology(parameters.rheology), _motion_parameters(parameters.motion),
      _p(parameters.interaction), _dt(parameters.interaction.initial_step)
{
  const meshing::TankGeometry& tank = parameters.tank;
  const RigidPipeParameters& pipe = parameters.pipe;
  // A half tank allows vertical motion only: x is held at rest.
  if (tank.half)
  {
    if (_p.pipe_motion.prescribed(0) and !_p.pipe_motion.velocity[0].is_rest())
      throw std::invalid_argument("a half tank allows vertical pipe motion only");
    _p.pipe_motion.policy[0] = MotionPolicy::prescribed;
    _p.pipe_motion.velocity[0] = VelocityHistory::rest();
  }
  _p.validate();
  _motion_parameters.validate();
  parameters.rheology.validate();
  if (std::abs(pipe.outer_diameter - tank.pipe_diameter) > 1e-12)
    throw std::invalid_argument("the pipe diameter differs from the mesh's");
  _pipe = std::make_unique<RigidPipe>(pipe, _p.pipe_motion, _p.initial_displacement,
                                      _p.initial_velocity);
  _pipe->set_max_order(_p.time_order);
  // (before the mesh: a re-consolidation that fails up to the start time
  // fails before gmsh runs; the plane model is placed on the first mesh)
  _soil = make_soil_model(parameters.soil, tank, parameters.rheology, _p.consolidation_start);
  // F_drag is measured along the prescribed motion, else against the net
  // load that drives a free pipe (up for a buoyant one).
  _drag_direction = _p.pipe_motion.prescribed_direction();
  if (_drag_direction == std::array<double, 2>{0, 0})
  {
    const auto W = pipe.weight();
    const auto B = buoyancy();
    std::array<double, 2> net = {_pipe->free()[0] ? W[0] + B[0] : 0.0,
                                 _pipe->free()[1] ? W[1] + B[1] : 0.0};
    const double n = std::hypot(net[0], net[1]);
    _drag_direction = n > 0 ? std::array<double, 2>{net[0] / n, net[1] / n}
                            : std::array<double, 2>{0, 1};
  }
  build_mesh();
  fill_rheology(0.0);
}

PipeSoilInteraction::~PipeSoilInteraction() = default;

std::array<double, 2> PipeSoilInteraction::pipe_centre() const
{
  const auto& w = _pipe->displacement();
  return {_tank.pipe_x + w[0], _tank.pipe_y + _p.initial_elevation_shift + w[1]};
}

double PipeSoilInteraction::pipe_element_size() const
{
  return std::numbers::pi * _tank.pipe_diameter / _tank.pipe_segments;
}

bool PipeSoilInteraction::mesh_changed()
{
  const bool changed = _mesh_changed;
  _mesh_changed = false;
  return changed;
}

void PipeSoilInteraction::build_mesh(std::optional<std::array<double, 2>> w)
{
  meshing::TankGeometry g = _tank;
  // Meshed where the pipe is, to the nanometre: gmsh's mesh is not a
  // continuous function of the geometry (a 1e-11 m shift can change the
  // triangulation), so runs whose pipe positions differ by round-off (2
  // ranks against 1) get the same mesh; the ALE motion takes up the rest
  // (< 0.5 nm).
  auto displacement = w ? *w : _pipe->displacement();
  for (double& d : displacement)
    d = std::round(d * 1e9) * 1e-9;
  g.pipe_x = _tank.pipe_x + displacement[0];
  g.pipe_y = _tank.pipe_y + _p.initial_elevation_shift + displacement[1];
  // Build everything first and swap it in only when all succeeded: a failed
  // regeneration (e.g. the pipe reached the surface) leaves the last mesh,
  // flow and motion intact for the caller's report.
  meshing::Domain domain = meshing::build_tank(_comm, g);
  std::unique_ptr<FlowSolver> flow = make_flow_solver(domain, _flow_parameters);
  flow->set_pipe_velocity(_pipe->velocity());
  std::unique_ptr<MeshMotion> motion;
  if (_p.mesh_policy.frame == MeshFrame::ale)
    motion = std::make_unique<MeshMotion>(domain, _motion_parameters);
  auto p_eff = std::make_shared<dolfinx::fem::Function<double>>(
      flow->viscosity().function_space());
  p_eff->name = "p_eff";
  _motion = std::move(motion);
  _flow = std::move(flow);
  _domain = std::move(domain);
  _p_eff = p_eff;
  _w_mesh = displacement;
  // The soil's state onto the new mesh (the old one lives on in the solver
  // until then).
  _soil->move_to(_domain, _timings);
  ++_meshes;
  _steps_on_mesh = 0;
  _mesh_changed = true;
}

double PipeSoilInteraction::regenerate()
{
  using clock = std::chrono::steady_clock;
  auto seconds = [](clock::time_point t)
  { return std::chrono::duration<double>(clock::now() - t).count(); };
  auto t0 = clock::now();
  // The old mesh back at the accepted pipe position, where the new one is
  // generated, so that both describe the same domain for the transfer.
  _motion->move({_pipe->displacement()[0] - _w_mesh[0],
                 _pipe->displacement()[1] - _w_mesh[1]});
  std::unique_ptr<FlowSolver> old = std::move(_flow);
  try
  {
    build_mesh();
  }
  catch (...)
  {
    _flow = std::move(old);
    throw;
  }
  _timings.remesh += seconds(t0);
  if (!old->has_solution())
    return std::numeric_limits<double>::quiet_NaN();
  if (_p.mesh_policy.transfer_state)
  {
    t0 = clock::now();
    try
    {
      _flow->initial_guess_from(*old);
    }
    catch (const std::runtime_error&)
    {
      // Thrown on every rank alike (StateTransfer agrees on failures):
      // the new mesh then starts from rest, as without a transfer.
      ++_transfer_failures;
      _flow->reset();
    }
    _timings.transfer += seconds(t0);
  }
  old.reset();
  if (!_p.mesh_policy.measure_jump or _step == 0)
    return std::numeric_limits<double>::quiet_NaN();

  // The same state (time, position, velocity, rheology) on the new mesh:
  // the change of the force is the discretisation difference of the meshes.
  if (at_rest(0.0))
    return std::numeric_limits<double>::quiet_NaN();
  t0 = clock::now();
  fill_rheology(_t);
  _flow->set_pipe_velocity(_pipe->velocity());
  FlowSolveStats st = _flow->solve();
  _total_newton += st.newton_iterations;
  double jump = std::numeric_limits<double>::quiet_NaN();
  if (st.converged)
  {
    const auto F = _flow->pipe_force().reaction;
    const auto B = buoyancy();
    const double scale = std::hypot(_last_force[0] - B[0], _last_force[1] - B[1]);
    if (scale > 0)
      jump = std::hypot(F[0] - _last_force[0], F[1] - _last_force[1]) / scale;
  }
  _timings.jump += seconds(t0);
  return jump;
}

void PipeSoilInteraction::prepare_output() { fill_rheology(_t); }

void PipeSoilInteraction::save_state(io::StateArchive& a)
{
  a.put("run.clock", std::vector<double>{_t, _dt, double(_step), double(_meshes),
                                         double(_steps_on_mesh), _arrest_time,
                                         _arrest_lower, double(_total_newton),
                                         double(_transfer_failures)});
  a.put("run.mesh_displacement", _w_mesh);
  a.put("run.last_force", _last_force);
  a.put("run.timings", std::vector<double>{_timings.remesh, _timings.transfer,
                                           _timings.jump, _timings.flow,
                                           _timings.consolidation, _timings.rheology,
                                           _timings.motion});
  _pipe->save_state(a, "pipe.");
  _soil->save_state(a);
  _flow->save_state(a, "flow.");
  // A factorisation kept from earlier steps makes the next Newton steps
  // differ (at the Krylov tolerance) from those of a restart, which has none.
  _flow->drop_factorization();
}

void PipeSoilInteraction::load_state(const io::StateArchive& a)
{
  _soil->check_checkpoint(a);
  const auto& c = a.array("run.clock", 9);
  const auto& wm = a.array("run.mesh_displacement", 2);
  _pipe->load_state(a, "pipe.");
  // The mesh the run was on: generated where it was, moved to the pipe;
  // then the soil's state, which lives on that mesh.
  build_mesh(std::array<double, 2>{wm[0], wm[1]});
  _flow->load_state(a, "flow.");
  if (_motion)
    _motion->move({_pipe->displacement()[0] - _w_mesh[0],
                   _pipe->displacement()[1] - _w_mesh[1]});
  _soil->load_state(a);
  _t = c[0];
  _dt = c[1];
  _step = int(c[2]);
  _meshes = int(c[3]);
  _steps_on_mesh = int(c[4]);
  _arrest_time = c[5];
  _arrest_lower = c[6];
  _total_newton = long(c[7]);
  _transfer_failures = int(c[8]);
  const auto& F = a.array("run.last_force", 2);
  _last_force = {F[0], F[1]};
  const auto& tm = a.array("run.timings", 7);
  _timings = {tm[0], tm[1], tm[2], tm[3], tm[4], tm[5], tm[6]};
  _mesh_changed = true;
  fill_rheology(_t);
}

void PipeSoilInteraction::fill_rheology(double t)
{
  _soil->fill_rheology(t, *_flow, *_p_eff, _timings);
}

PipeLocation PipeSoilInteraction::pipe_location() const
{
  return {pipe_centre(), 0.5 * _tank.pipe_diameter};
}

std::array<double, 2> PipeSoilInteraction::buoyancy() const
{
  return hydrostatic_force(_flow_parameters.density, _tank.pipe_diameter,
                           _flow_parameters.gravity);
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

bool PipeSoilInteraction::at_rest(double dt) const
{
  const PipeMotionParameters& m = _pipe->motion();
  return !m.any_free() and m.max_prescribed_speed(_t, _t + dt) == 0
         and _flow_parameters.gravity[0] == 0;
}

double PipeSoilInteraction::land_on(double dt, double remaining, bool adaptive)
{
  // Land on a target time exactly without a sliver of a last step.
  if (dt >= remaining)
    return remaining;
  if (adaptive and dt > 0.7 * remaining)
    return 0.5 * remaining;
  return dt;
}

double PipeSoilInteraction::stress_scale(double t, double speed)
{
  return stress_scale_of(_soil->pipe_effective_stress(t, _t, pipe_location(), _timings), speed);
}

double PipeSoilInteraction::stress_scale_of(double p_eff, double speed) const
{
  return _rheology.yield_stress(p_eff)
         + _rheology.viscosity(p_eff) * speed / _tank.pipe_diameter;
}

double PipeSoilInteraction::limit_prescribed_step(double dt)
{
  const PipeMotionParameters& m = _p.pipe_motion;
  // Travel per step on a moving mesh: the mesh follows the pipe and its
  // quality is checked at most this far apart.
  if (_p.mesh_policy.frame == MeshFrame::ale)
  {
    const double h = _p.travel_per_step * pipe_element_size();
    for (int k = 0; k < 30; ++k)
    {
      const double speed = m.max_prescribed_speed(_t, _t + dt);
      if (speed * dt <= h * (1 + 1e-12))
        break;
      dt = std::max(_p.min_step, 0.99 * h / speed);
    }
  }
  // The rheology at the pipe: the force of a prescribed motion follows the
  // stress scale tau_y + eta U/D; sample it finely enough (also while the
  // pipe rests: the steps are cheap then, and the u_e history is recorded).
  // (every soil model: the plane model extrapolates its p' at the pipe from
  // its last steps; issue 36: its steps were not limited. Without
  // re-consolidation the scale is constant and limits nothing.)
  const double speed = m.max_prescribed_speed(_t, _t + dt);
  const double U = std::max(speed, m.max_prescribed_speed(0, _p.end_time));
  const double s0 = stress_scale(_t, U);
  for (int k = 0; k < 30; ++k)
  {
    const double change = std::abs(stress_scale(_t + dt, U) - s0);
    if (change <= _p.rheology_change * s0 or dt <= _p.min_step)
      break;
    dt = std::max(_p.min_step,
                  dt * std::clamp(0.9 * _p.rheology_change * s0 / change, 0.1, 0.9));
  }
  return dt;
}

bool PipeSoilInteraction::rheology_outran_prediction(double dt)
{
  // The soil's p' at the pipe, now that it has been advanced to t + dt: its
  // change may exceed what the prediction of limit_prescribed_step foresaw
  // (the plane model's extrapolation: p' leaving 0 when the drainage
  // reaches the pipe). Retried before the flow is solved: a step of the
  // soil model costs little.
  if (!(_p.rheology_change > 0) or dt <= _p.min_step * 1.0001)
    return false;
  const std::optional<PipeStressChange> p = _soil->trial_pipe_effective_stress(pipe_location());
  if (!p)
    return false; // (the prediction is exact)
  const PipeMotionParameters& m = _p.pipe_motion;
  const double U = std::max(m.max_prescribed_speed(_t, _t + dt), m.max_prescribed_speed(0, _p.end_time));
  const double s0 = stress_scale_of(p->accepted, U);
  const double change = std::abs(stress_scale_of(p->trial, U) - s0);
  // (1.5: the limit is aimed at with 0.9 of it; a step is not retried for
  // the error of that aim)
  if (change <= 1.5 * _p.rheology_change * s0)
    return false;
  _soil->correct_prediction(*p, dt); // (the next aim reads it)
  _dt = std::max(_p.min_step, dt * std::clamp(0.9 * _p.rheology_change * s0 / change, 0.1, 0.9));
  return true;
}

/// The step size: dt (or the fixed step), limited for a prescribed motion
/// and landed on the next velocity-table time and on the end time; `target`
/// is the time it lands on exactly (NaN: none), so the clock has no
/// rounding sliver before a breakpoint or the end.
double PipeSoilInteraction::choose_step(double& target)
{
  const bool fixed = _p.fixed_step > 0;
  const PipeMotionParameters& motion = _pipe->motion();
  double dt = fixed ? _p.fixed_step : _dt;
  target = std::numeric_limits<double>::quiet_NaN();
  auto land = [&](double t_target, bool adaptive)
  {
    const double remaining = t_target - _t;
    const double landed = land_on(dt, remaining, adaptive);
    if (landed == remaining)
      target = t_target;
    else if (landed != dt) // shortened to half way: no target reached
      target = std::numeric_limits<double>::quiet_NaN();
    dt = landed;
  };
  if (!fixed and motion.prescribed_motion())
  {
    dt = limit_prescribed_step(dt);
    land(motion.next_breakpoint(_t), true);
  }
  land(_p.end_time, !fixed);
  _dt = dt;
  return dt;
}

/// The mesh moved (ALE) to the predicted pipe position; regenerated around
/// the pipe (at most once per step: `remesh`) when the mesh policy says so.
MeshQuality PipeSoilInteraction::move_mesh_to(const std::array<double, 2>& w_pred,
                                              RemeshReason& remesh, StepRecord& rec)
{
  auto seconds = [](clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); };
  auto d = [&](const std::array<double, 2>& w)
  { return std::array<double, 2>{w[0] - _w_mesh[0], w[1] - _w_mesh[1]}; };
  auto tm = clock::now();
  MeshQuality q = _motion->move(d(w_pred));
  _timings.motion += seconds(tm);
  if (remesh == RemeshReason::none)
  {
    const auto dw = d(w_pred);
    const RemeshReason why = _p.mesh_policy.reason(_steps_on_mesh, std::hypot(dw[0], dw[1]), q);
    if (why != RemeshReason::none)
    {
      rec.remesh_jump = regenerate();
      remesh = why;
      tm = clock::now();
      q = _motion->move(d(w_pred));
      _timings.motion += seconds(tm);
    }
  }
  if (q.inverted)
    throw StepFailure(fmt::format(
        "t = {:.6g} s: the mesh would invert even after regeneration (pipe displacement step "
        "{:.3g} m); the pipe may be leaving the soil",
        _t, std::hypot(w_pred[0] - _pipe->displacement()[0], w_pred[1] - _pipe->displacement()[1])));
  return q;
}

/// Initial guess: the last flow scaled to the predicted pipe speed, the
/// prescribed components at their exact values.
void PipeSoilInteraction::guess_flow(const PipeVelocityLaw& law, double dt)
{
  const auto v = _pipe->velocity();
  const auto vp = _pipe->predicted_velocity(dt);
  const double s0 = std::hypot(v[0], v[1]), s1 = std::hypot(vp[0], vp[1]);
  if (s0 > 0 and s1 > 0 and _flow->has_solution())
    _flow->scale_velocity(std::clamp(s1 / s0, 0.2, 5.0));
  auto U = _flow->pipe_velocity();
  for (int i = 0; i < 2; ++i)
    if (!law.free[i])
      U[i] = vp[i];
  _flow->set_pipe_velocity(U);
}

/// The step's record after it was accepted: state, forces, p' and the
/// rheology at the pipe, counters, arrest.
void PipeSoilInteraction::record_step(StepRecord& rec, double dt, const PipeForce& F,
                                      const MeshQuality& q, bool rest, double err)
{
  rec.step = _step;
  rec.t = _t;
  rec.dt = dt;
  rec.w = _pipe->displacement();
  rec.v = _pipe->velocity();
  rec.F_fluid = F.reaction;
  rec.F_struct = _pipe->structural_force();
  const auto B = buoyancy();
  rec.F_drag = -((F.reaction[0] - B[0]) * _drag_direction[0]
                 + (F.reaction[1] - B[1]) * _drag_direction[1]);
  _soil->probe(rec, pipe_location(), _t, dt);
  rec.tau_y_pipe = _rheology.yield_stress(rec.p_eff_pipe);
  rec.eta_pipe = _rheology.viscosity(rec.p_eff_pipe);
  rec.mesh_quality = q.worst();
  rec.error_estimate = err;
  rec.mesh = _meshes;
  const std::array<double, 2> dw = {rec.w[0] - _w_mesh[0], rec.w[1] - _w_mesh[1]};
  rec.travel = std::hypot(dw[0], dw[1]);
  double speed = 0;
  for (int i = 0; i < 2; ++i)
    if (_pipe->free()[i])
      speed = std::hypot(speed, rec.v[i]);
  // Exact yield: arrested when the soil holds the pipe rigidly (no yielded
  // point next to it); regularised: when it creeps slower than arrest_speed.
  rec.arrested = _pipe->motion().any_free()
                 and (_flow->exact_yield()
                          ? (rest or _flow->pipe_rigidly_held())
                          : speed < _p.arrest_speed);
  if (rec.arrested and _arrest_time < 0)
  {
    _arrest_time = _t;
    _arrest_lower = _t - dt;
  }
  else if (!rec.arrested)
    _arrest_time = -1;
}

StepRecord PipeSoilInteraction::step()
{
  auto seconds = [](clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); };
  Attempt a;
  a.start = clock::now();
  if (finished())
    throw std::logic_error("PipeSoilInteraction::step() called after end_time");
  const bool fixed = _p.fixed_step > 0;
  const bool ale = _p.mesh_policy.frame == MeshFrame::ale;
  const bool any_free = _pipe->motion().any_free();
  // Free components: the displacement-error estimate sets the step; fully
  // prescribed motion has none (its displacement is exact).
  const bool error_control = !fixed and any_free;
  const int order_exponent = _pipe->order() + 1;
  int failures = 0;
  while (true)
  {
    double target;
    const double dt = choose_step(target);
    MeshQuality q;
    if (ale)
      q = move_mesh_to(_pipe->predicted_displacement(dt), a.remesh, a.record);
    fill_rheology(_t + dt);
    if (!fixed and !any_free and rheology_outran_prediction(dt))
    {
      ++a.record.rejected;
      continue;
    }
    const PipeVelocityLaw law = _pipe->velocity_law(dt);
    _flow->checkpoint();
    guess_flow(law, dt);
    FlowSolveStats st;
    int coupling_its = 1;
    const auto t_flow = clock::now();
    const bool rest = at_rest(dt);
    if (rest)
    {
      // A pipe held at rest: the fluid is hydrostatic whatever its rheology.
      _flow->set_rest_state(_tank.height);
      st.converged = true;
    }
    else if (_p.coupling == CouplingScheme::implicit)
      st = _flow->solve_coupled(law);
    else
      st = solve_staggered(law, coupling_its);
    _timings.flow += seconds(t_flow);
    a.total_newton += st.newton_iterations;
    if (!st.converged)
    {
      _flow->restore_checkpoint();
      ++failures;
      ++a.record.rejected;
      if (fixed or failures >= _p.max_step_failures or dt / 4 < _p.min_step)
        throw StepFailure(fmt::format("t = {:.6g} s: the coupled solve failed {} time(s), last "
                                      "with step {:.3g} s: {}",
                                      _t, failures, dt, st.message));
      _dt = dt / 4;
      continue;
    }
    const auto v_new = _flow->pipe_velocity();
    const auto w_new = _pipe->displacement_after(dt, v_new);
    const double err = any_free ? _pipe->error_estimate(dt, w_new) : 0.0;
    const double tol = _p.displacement_tolerance;
    const double factor = err > 0 ? 0.9 * std::pow(tol / err, 1.0 / order_exponent) : 1e300;
    if (error_control and err > tol and dt > _p.min_step * 1.0001)
    {
      // Retry from the last step's flow; on a regenerated mesh keep this
      // converged flow, the better guess.
      if (a.remesh == RemeshReason::none)
        _flow->restore_checkpoint();
      ++a.record.rejected;
      _dt = std::max(_p.min_step, dt * std::clamp(factor, 0.2, 0.9));
      continue;
    }
    // Accept. The force of the solve (on the mesh it was solved on); at
    // rest the fluid force is Archimedes' buoyancy exactly (the discrete
    // rest state is only Newton's next initial guess: P1 pressure on curved
    // cells holds the hydrostatic field to O(h^3) only).
    _pipe->accept(dt, v_new, target);
    a.dt = dt;
    a.quality = q;
    if (rest)
      a.force.reaction = a.force.traction = buoyancy();
    else
      a.force = _flow->pipe_force();
    a.rest = rest;
    a.error = err;
    a.newton = st.newton_iterations;
    a.coupling = coupling_its;
    if (!fixed)
      _dt = std::min(_p.max_step, dt * std::clamp(factor, 0.5, _p.max_step_growth));
    return accept(a, std::isnan(target) ? _t + dt : target);
  }
}

StepRecord PipeSoilInteraction::accept(Attempt& a, double t)
{
  _soil->commit(t);
  _t = t;
  ++_step;
  ++_steps_on_mesh;
  // The mesh to the accepted pipe position (for output and the next step;
  // it moves by at most the step's error). The rheology fields follow the
  // nodes only when needed: the next step refills them, prepare_output()
  // too.
  if (_p.mesh_policy.frame == MeshFrame::ale)
  {
    const auto tm = clock::now();
    a.quality = _motion->move({_pipe->displacement()[0] - _w_mesh[0],
                               _pipe->displacement()[1] - _w_mesh[1]});
    _timings.motion += std::chrono::duration<double>(clock::now() - tm).count();
    _mesh_changed = true;
  }
  StepRecord rec = a.record;
  record_step(rec, a.dt, a.force, a.quality, a.rest, a.error);
  rec.newton_iterations = a.newton;
  rec.total_newton_iterations = a.total_newton;
  rec.coupling_iterations = a.coupling;
  rec.remeshed = a.remesh != RemeshReason::none;
  rec.remesh_reason = a.remesh;
  _total_newton += a.total_newton;
  _last_force = a.force.reaction;
  rec.wall_time = std::chrono::duration<double>(clock::now() - a.start).count();
  return rec;
}

void PipeSoilInteraction::begin_driven_step(double dt, const std::array<double, 2>& w_predicted)
{
  if (!(dt > 0))
    throw std::invalid_argument(fmt::format("begin_driven_step: dt = {:g} s must be > 0", dt));
  Attempt d;
  d.start = clock::now();
  d.dt = dt;
  d.remesh = _driven_remesh;
  d.record.remesh_jump = _driven_jump;
  if (_p.mesh_policy.frame == MeshFrame::ale)
    d.quality = move_mesh_to(w_predicted, d.remesh, d.record);
  _driven_remesh = d.remesh;
  _driven_jump = d.record.remesh_jump;
  fill_rheology(_t + dt);
  _flow->checkpoint();
  _driven = d;
}

FlowSolveStats PipeSoilInteraction::solve_driven(const std::array<double, 2>& velocity,
                                                  PipeForce& force)
{
  if (!_driven)
    throw std::logic_error("solve_driven() outside a driven step");
  const auto t0 = clock::now();
  FlowSolveStats st;
  if (velocity[0] == 0 and velocity[1] == 0)
  {
    // The pipe at rest: the fluid is hydrostatic whatever its rheology, and
    // the force is Archimedes' buoyancy exactly (as in step()).
    _flow->set_pipe_velocity({0, 0});
    _flow->set_rest_state(_tank.height);
    st.converged = true;
    force.reaction = force.traction = buoyancy();
    _driven->rest = true;
  }
  else
  {
    // The last flow scaled to the new speed: the response of a Newtonian
    // soil exactly, a close guess of a Bingham one.
    const auto U = _flow->pipe_velocity();
    const double s0 = std::hypot(U[0], U[1]), s1 = std::hypot(velocity[0], velocity[1]);
    if (s0 > 0 and _flow->has_solution())
      _flow->scale_velocity(std::clamp(s1 / s0, 0.2, 5.0));
    _flow->set_pipe_velocity(velocity);
    st = _flow->solve();
    if (st.converged)
      force = _flow->pipe_force();
    _driven->rest = false;
  }
  _driven->total_newton += st.newton_iterations;
  _driven->force = force;
  _timings.flow += std::chrono::duration<double>(clock::now() - t0).count();
  return st;
}

std::optional<double> PipeSoilInteraction::driven_tangent()
{
  if (!_driven or _driven->rest)
    return std::nullopt;
  return _flow->pipe_force_tangent(1);
}

StepRecord PipeSoilInteraction::accept_driven_step(const std::array<double, 2>& w,
                                                    const std::array<double, 2>& v)
{
  if (!_driven)
    throw std::logic_error("accept_driven_step() outside a driven step");
  Attempt d = std::move(*_driven);
  _driven.reset();
  _driven_remesh = RemeshReason::none;
  _driven_jump = std::numeric_limits<double>::quiet_NaN();
  _pipe->impose(d.dt, w, v);
  d.newton = d.total_newton; // (every solve of the beam's iterations)
  return accept(d, _t + d.dt);
}

void PipeSoilInteraction::abandon_driven_step()
{
  if (!_driven)
    return;
  _total_newton += _driven->total_newton;
  _flow->restore_checkpoint();
  _driven.reset();
}

} // namespace liquepipe
