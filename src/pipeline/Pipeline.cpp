// liquepipe — the flexible pipeline's time step (issue 23).
#include "pipeline/Pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

namespace liquepipe::pipeline
{

namespace
{
using clock = std::chrono::steady_clock;
double seconds(clock::time_point t)
{
  return std::chrono::duration<double>(clock::now() - t).count();
}

/// The message of the lowest-numbered failed section (or -1: none), on
/// every rank: it is known on its group only. Collective on the world.
std::string agree_on_failure(const calibration::RankGroups& g, int section,
                             const std::string& message)
{
  int mine = section < 0 ? std::numeric_limits<int>::max() : section, first = 0;
  MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, g.world);
  if (first == std::numeric_limits<int>::max())
    return {};
  // The owning group's leader (groups are consecutive ranks).
  const int root = g.owner(std::size_t(first)) * g.size;
  int rank;
  MPI_Comm_rank(g.world, &rank);
  std::string text = rank == root ? message : std::string();
  int n = int(text.size());
  MPI_Bcast(&n, 1, MPI_INT, root, g.world);
  text.resize(std::size_t(n));
  MPI_Bcast(text.data(), n, MPI_CHAR, root, g.world);
  return text;
}
} // namespace

void PipelineParameters::validate() const
{
  auto need = [](bool ok, const char* field, double value, const char* allowed)
  {
    if (!ok)
      throw std::invalid_argument(
          fmt::format("pipeline parameters: {} = {:g}: must be {}", field, value, allowed));
  };
  need(end_time > 0, "end_time", end_time, "> 0 [s]");
  need(initial_step > 0, "initial_step", initial_step, "> 0 [s]");
  need(min_step > 0 and min_step <= initial_step, "min_step", min_step,
       "> 0 and <= initial_step [s]");
  need(max_step >= initial_step, "max_step", max_step, ">= initial_step [s]");
  need(fixed_step >= 0, "fixed_step", fixed_step, ">= 0 [s] (0: adaptive)");
  need(displacement_tolerance > 0, "displacement_tolerance", displacement_tolerance, "> 0 [m]");
  need(max_step_growth > 1, "max_step_growth", max_step_growth, "> 1");
  need(max_step_failures >= 1, "max_step_failures", max_step_failures, ">= 1");
  need(coupling_tolerance > 0 and coupling_tolerance < 1, "coupling_tolerance",
       coupling_tolerance, "in (0, 1)");
  need(coupling_max_iterations >= 1, "coupling_max_iterations", coupling_max_iterations, ">= 1");
  need(velocity_floor > 0, "velocity_floor", velocity_floor, "> 0 [m/s]");
  need(tangent_probe > 0, "tangent_probe", tangent_probe, "> 0 [m/s]");
}

std::string PipelineParameters::describe() const
{
  return fmt::format(
      "  time: end {:g} s, first step {:g} s, steps in [{:g}, {:g}] s{}, displacement "
      "tolerance {:g} m per step\n"
      "  coupling: Newton on the station velocities (the sections' tangents, or secants), "
      "tolerance {:g}, at most {} iterations",
      end_time, initial_step, min_step, max_step,
      fixed_step > 0 ? fmt::format(" (fixed: {:g} s)", fixed_step) : std::string(),
      displacement_tolerance, coupling_tolerance, coupling_max_iterations);
}

double rigid_translation_stiffness(const beam::BeamParameters& b)
{
  double k = 0;
  for (const auto& s : b.supports)
  {
    if (s.kind == beam::SupportKind::clamped or s.kind == beam::SupportKind::pinned)
      return std::numeric_limits<double>::infinity();
    if (s.kind == beam::SupportKind::spring)
      k += s.stiffness;
  }
  return k / b.length;
}

Pipeline::Pipeline(const calibration::RankGroups& groups, const beam::BeamParameters& beam,
                   std::vector<double> stations, std::vector<double> weight,
                   const PipelineParameters& parameters, const SectionFactory& factory)
    : _groups(groups), _p(parameters), _stations(std::move(stations)),
      _weight(std::move(weight)), _beam(beam, _stations)
{
  _p.validate();
  const std::size_t N = _stations.size();
  if (_weight.size() != N)
    throw std::invalid_argument("pipeline: one weight per station is needed");
  _sections.resize(N);
  _records.resize(N);
  // A section that cannot be built (its mesh, say) stops every rank, not
  // only its group's.
  int failed = -1;
  std::string why;
  for (std::size_t i = 0; i < N; ++i)
    if (owns(i))
      try
      {
        _sections[i] = factory(i, _groups.comm);
      }
      catch (const std::exception& e)
      {
        if (failed < 0)
          failed = int(i), why = fmt::format("section {} could not be set up: {}", i + 1, e.what());
      }
  if (const std::string message = agree_on_failure(_groups, failed, why); !message.empty())
    throw PipelineFailure(message);
  _tangent.assign(N, 0.0);
  _dt = _p.fixed_step > 0 ? _p.fixed_step : _p.initial_step;
}

beam::StationResponse Pipeline::respond(const std::vector<double>& v, int& failed,
                                        double& section_time, double& exchange_time,
                                        long& newton)
{
  const std::size_t N = _stations.size();
  // Per station: F, the tangent (the method's, or the first step's probe),
  // failure, Newton iterations, whether the tangent is the method's; each
  // filled by the owning group's leader only, so the sum is the value.
  std::vector<double> local(5 * N, 0.0), global(5 * N, 0.0);
  const auto t0 = clock::now();
  for (std::size_t i = 0; i < N; ++i)
  {
    if (!owns(i))
      continue;
    PipeSoilInteraction& s = *_sections[i];
    double F = std::numeric_limits<double>::quiet_NaN(), T = 0, F_probe = 0;
    int bad = 0, its = 0, exact = 0;
    std::string why;
    const bool probe_needed = !_have_tangent and (!s.has_driven_tangent() or v[i] == 0);
    const double probe = std::max(1e-2 * std::abs(v[i]), _p.tangent_probe);
    try
    {
      // No tangent yet and none from the method (or the pipe at rest: no
      // solve to take it from): a finite difference, the probe solved
      // first so that the section's last solve (the one accepted) is at v.
      if (probe_needed)
      {
        PipeForce f;
        const FlowSolveStats st = s.solve_driven({0, v[i] + probe}, f);
        its += st.newton_iterations;
        if (!st.converged)
          why = fmt::format("section {} at v = {:.4g} m/s (the tangent's probe): {}", i + 1,
                            v[i] + probe,
                            st.message.empty() ? "the flow solve did not converge" : st.message);
        bad |= !st.converged;
        F_probe = f.reaction[1];
      }
      PipeForce f;
      const FlowSolveStats st = s.solve_driven({0, v[i]}, f);
      its += st.newton_iterations;
      if (!st.converged and !bad)
        why = fmt::format("section {} at v = {:.4g} m/s: {}", i + 1, v[i],
                          st.message.empty() ? "the flow solve did not converge" : st.message);
      bad |= !st.converged;
      F = f.reaction[1];
    }
    catch (const std::exception& e)
    {
      bad = 1;
      why = fmt::format("section {}: {}", i + 1, e.what());
    }
    // The group agrees before its next collective (the tangent's solve).
    int group_bad = bad;
    MPI_Allreduce(&bad, &group_bad, 1, MPI_INT, MPI_MAX, _groups.comm);
    bad = group_bad;
    if (!bad and s.has_driven_tangent())
      if (const auto t = s.driven_tangent(); t and std::isfinite(*t) and *t < 0)
        T = *t, exact = 1; // a resistance: F falls as v grows
    if (!exact and probe_needed and !bad)
      T = (F_probe - F) / probe;
    if (bad and _failure_section < 0)
    {
      _failure_section = int(i);
      _failure = why.empty() ? fmt::format("section {}: the flow solve failed", i + 1) : why;
    }
    if (_groups.leader)
    {
      local[i] = bad ? 0.0 : F;
      local[N + i] = T;
      local[2 * N + i] = bad;
      local[3 * N + i] = its;
      local[4 * N + i] = exact;
    }
  }
  section_time += seconds(t0);
  const auto t1 = clock::now();
  MPI_Allreduce(local.data(), global.data(), int(local.size()), MPI_DOUBLE, MPI_SUM,
                _groups.world);
  exchange_time += seconds(t1);
  beam::StationResponse r;
  r.force.assign(global.begin(), global.begin() + N);
  r.tangent.resize(N);
  failed = 0;
  for (std::size_t i = 0; i < N; ++i)
  {
    failed += global[2 * N + i] > 0;
    newton += long(global[3 * N + i]);
    if (global[4 * N + i] > 0)
    {
      r.tangent[i] = global[N + i]; // the flow method's own
      continue;
    }
    double T = _have_tangent ? _tangent[i] : global[N + i];
    if (_have_last)
    {
      // The secant of this station's last two iterates (the sections are
      // independent: the interface Jacobian is diagonal). A resistance
      // falls with the velocity (T < 0); a secant over a velocity change
      // at the round-off of the force is not trusted.
      const double dv = v[i] - _last_v[i];
      const double scale = std::max({std::abs(v[i]), std::abs(_last_v[i]), _p.velocity_floor});
      if (std::abs(dv) > 1e-6 * scale)
      {
        const double secant = (r.force[i] - _last_F[i]) / dv;
        if (std::isfinite(secant) and secant < 0)
          T = secant;
      }
    }
    r.tangent[i] = T;
  }
  if (failed)
  {
    std::fill(r.force.begin(), r.force.end(), std::numeric_limits<double>::quiet_NaN());
    return r;
  }
  _tangent = r.tangent;
  _have_tangent = true;
  _last_v = v;
  _last_F = r.force;
  _have_last = true;
  return r;
}

PipelineStep Pipeline::step()
{
  const auto t_start = clock::now();
  if (finished())
    throw std::logic_error("Pipeline::step() called after end_time");
  const std::size_t N = _stations.size();
  const bool fixed = _p.fixed_step > 0;
  PipelineStep out;
  int failures = 0;
  auto abandon = [&]
  {
    for (std::size_t i = 0; i < N; ++i)
      if (owns(i))
        _sections[i]->abandon_driven_step();
  };
  while (true)
  {
    // The step, landing on end_time without a sliver.
    double dt = fixed ? _p.fixed_step : _dt;
    const double remaining = _p.end_time - _t;
    bool lands = false;
    if (dt >= remaining * (1 - 1e-12) or (!fixed and remaining - dt < 0.1 * dt))
    {
      dt = remaining;
      lands = true;
    }
    const int order = _beam.order();
    const std::vector<double> w_pred = _beam.predicted_station_displacement(dt);

    // Every section to the predicted position, its soil to t + dt.
    int bad = -1;
    std::string why;
    for (std::size_t i = 0; i < N; ++i)
      if (owns(i))
        try
        {
          _sections[i]->begin_driven_step(dt, {0, w_pred[i]});
        }
        catch (const std::exception& e)
        {
          if (bad < 0)
            bad = int(i), why = fmt::format("section {}: {}", i + 1, e.what());
        }
    if (const std::string message = agree_on_failure(_groups, bad, why); !message.empty())
    {
      abandon();
      // The mesh cannot follow: a smaller step will not help.
      throw PipelineFailure(
          fmt::format("t = {:.6g} s: a section could not start the step: {}", _t, message));
    }

    // The beam's implicit step on the station velocities.
    const beam::Beam::State saved = _beam.state_copy();
    _failure.clear();
    _failure_section = -1;
    _have_last = false;
    int failed = 0;
    auto law = [&](const std::vector<double>& v)
    {
      int f = 0;
      beam::StationResponse r
          = respond(v, f, out.section_time, out.exchange_time, out.newton_iterations);
      failed = std::max(failed, f);
      return r;
    };
    // The beam's own failures (a singular step matrix) are the same on
    // every rank: retried as a failed coupling.
    beam::BeamStepStats st;
    std::string beam_error;
    try
    {
      st = _beam.step(dt, law, _weight, _p.coupling_tolerance, _p.velocity_floor,
                      _p.coupling_max_iterations);
    }
    catch (const std::exception& e)
    {
      beam_error = e.what();
      st.converged = false;
    }
    _total_coupling += st.iterations;
    if (!st.converged or failed)
    {
      _beam.restore(saved);
      abandon();
      ++failures;
      ++out.rejected;
      const std::string section_error
          = failed ? agree_on_failure(_groups, _failure_section, _failure) : std::string();
      if (fixed or failures >= _p.max_step_failures or dt / 4 < _p.min_step)
        throw PipelineFailure(fmt::format(
            "t = {:.6g} s: the coupled step failed {} time(s), last with step {:.3g} s: {}", _t,
            failures, dt,
            failed ? fmt::format("{} section solve(s) failed ({})", failed, section_error)
            : !beam_error.empty()
                ? beam_error
                : fmt::format("the coupling did not converge in {} iterations (update "
                              "{:.3g} of the velocity)",
                              st.iterations, st.residual)));
      _dt = dt / 4;
      continue;
    }

    // Milne's estimate, as RigidPipe::error_estimate, at the worst station.
    const std::vector<double> w_new = _beam.station_displacement();
    const double c = milne_constant(order);
    double err = 0;
    for (std::size_t i = 0; i < N; ++i)
      err = std::max(err, c * std::abs(w_new[i] - w_pred[i]));
    const double tol = _p.displacement_tolerance;
    const double factor = err > 0 ? 0.9 * std::pow(tol / err, 1.0 / (order + 1)) : 1e300;
    if (!fixed and err > tol and dt > _p.min_step * 1.0001)
    {
      _beam.restore(saved);
      abandon();
      ++out.rejected;
      _dt = std::max(_p.min_step, dt * std::clamp(factor, 0.2, 0.9));
      continue;
    }

    // Accept.
    const std::vector<double> v_new = _beam.station_velocity();
    int arrested = 0;
    for (std::size_t i = 0; i < N; ++i)
      if (owns(i))
      {
        _records[i] = _sections[i]->accept_driven_step({0, w_new[i]}, {0, v_new[i]});
        _records[i].coupling_iterations = st.iterations; // the pipeline's, as in pipe.csv of a run
        _records[i].error_estimate = err;
        _records[i].rejected = out.rejected;
        arrested += _groups.leader and _records[i].arrested;
      }
    MPI_Allreduce(&arrested, &out.arrested, 1, MPI_INT, MPI_SUM, _groups.world);
    _t = lands ? _p.end_time : _t + dt;
    ++_step;
    if (!fixed)
      _dt = std::min(_p.max_step, dt * std::clamp(factor, 0.5, _p.max_step_growth));
    out.step = _step;
    out.t = _t;
    out.dt = dt;
    out.coupling_iterations = st.iterations;
    out.coupling_residual = st.residual;
    out.error_estimate = err;
    out.w = w_new;
    out.v = v_new;
    out.F = _beam.station_force();
    out.wall_time = seconds(t_start);
    return out;
  }
}

} // namespace liquepipe::pipeline
