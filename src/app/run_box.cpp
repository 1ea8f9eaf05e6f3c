// liquepipe run, 3D (domain.kind = "box", issue 38): a rigid pipe of finite
// length, or spanning the box, dragged at a prescribed velocity at constant
// depth (the fixed-mesh reduced model) through re-consolidating liquefied
// sand. Per time step: p'(depth, t) of the column (Eqs. 10-14) -> tau_y, eta
// at every node (Eqs. 4-7) -> regularised Bingham Stokes flow in the box
// (Eqs. 1-3, 8; flow/BinghamStokes3D, flow/AugmentedLagrangian3D) -> the fluid force on the pipe (N),
// per metre of pipe, and along it (force_profile.csv). forces.csv,
// force_profile.csv, fields.xdmf, summary.toml.
#include "app/commands.h"
#include "common/Clock.h"
#include "consolidation/ConsolidationHistory.h"
#include "flow/BoxFlow.h"
#include "format/CsvTable.h"
#include "format/Results.h"
#include "format/Summary.h"
#include "format/XdmfTimeSeries.h"
#include "scene/BoxScene.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/io/XDMFFile.h>
#include <dolfinx/mesh/Mesh.h>
#include <fmt/format.h>
#include <fmt/ranges.h>

namespace liquepipe::app
{
namespace
{
namespace fs = std::filesystem;

/// The box run's state and outputs.
class BoxRun
{
public:
  BoxRun(MPI_Comm comm, const CommonOptions& options)
      : _comm(comm), _options(options), _scene(io::Scene::from_file(options.scene_file))
  {
    MPI_Comm_size(comm, &_ranks);
    _name = io::read_scene_name(_scene);
    _spec = io::read_box_run(_scene, max_cells());
    _scene.check_no_unknown_keys();
    if (!_spec.ignored_keys.empty())
      logger()->warn("{}: consolidation.enabled = false: the re-consolidation is off, so {} "
                     "key(s) of its tables are ignored: {}",
                     _scene.file(), _spec.ignored_keys.size(),
                     fmt::format("{}", fmt::join(_spec.ignored_keys, ", ")));
    if (options.verify)
      throw std::runtime_error(_scene.file() + ": --verify is not available for 3D (box) "
                                               "scenes yet; refine domain.pipe_segments and "
                                               "far_size by hand and compare");
    if (options.restart_dir)
      throw std::runtime_error(_scene.file() + ": --restart is not available for 3D (box) "
                                               "scenes yet; run the scene again");
    _dir = options.out_dir ? *options.out_dir : fs::path("results") / _name;
  }

  void set_up();
  void loop();
  int finish();

private:
  MPI_Comm _comm;
  const CommonOptions& _options;
  int _ranks = 1;
  io::Scene _scene;
  std::string _name;
  io::BoxRunSpec _spec;
  fs::path _dir;
  std::unique_ptr<io::ResultsDirectory> _results;
  std::unique_ptr<BoxFlow> _flow;
  std::unique_ptr<ConsolidationHistory> _history;
  std::unique_ptr<io::CsvTable> _forces, _profile;
  std::unique_ptr<dolfinx::io::XDMFFile> _xdmf;
  std::int64_t _cells = 0;
  int _steps = 0, _newton = 0, _interrupted = 0, _code = 0, _warm = 0;
  std::int64_t _krylov = 0;
  double _next_output = 0, _F_max = 0, _t_flow = 0;
  std::array<double, 2> _F_last{0, 0};
  double _t_last = 0;
  std::string _failure;
  Clock::time_point _start = Clock::now();

  double max_cells() const
  {
    return _options.force ? std::numeric_limits<double>::infinity()
                          : meshing::default_max_box_cells;
  }
  double p_eff(double depth, double t) const
  {
    return _history ? _history->mean_effective_stress(std::clamp(depth, 0.0,
                                                                 _spec.geometry.height),
                                                      t)
                    : 0.0;
  }
  void step(double t);
  void write_fields(double t);
};

void BoxRun::set_up()
{
  const meshing::BoxGeometry& g = _spec.geometry;
  logger()->info("liquepipe run (3D box): scene \"{}\" ({}), {} rank{}", _name, _scene.file(),
                 _ranks, _ranks > 1 ? "s" : "");
  logger()->info("box {} x {} x {} m, pipe D = {} m, length {} m at ({}, {}){}{}", g.width,
                 g.height, g.length, g.pipe_diameter, g.pipe_length, g.pipe_x, g.pipe_y,
                 g.half_length ? ", mid-length symmetry" : "",
                 g.half_width ? ", vertical symmetry" : "");
  _results = std::make_unique<io::ResultsDirectory>(_comm, _dir);
  io::write_text(_comm, _results->staged("scene.toml"), _scene.resolved_text());

  const auto t0 = Clock::now();
  meshing::BoxDomain domain = meshing::build_box(_comm, g, max_cells());
  const auto& cells = *domain.mesh->topology().index_map(3);
  _cells = cells.size_global();
  if (_spec.linear_auto)
    _spec.flow.linear.method
        = _cells < (_spec.flow.method == FlowMethod::augmented_lagrangian
                        ? io::auto_direct_cells_alg2
                        : io::auto_direct_cells)
              ? LinearMethod::direct
              : LinearMethod::iterative;
  _flow = make_box_flow(domain, _spec.flow);
  logger()->info("mesh: {} tetrahedra, {} unknowns ({:.1f} s); linear solver: {}{}", _cells,
                 _flow->num_dofs(), seconds_since(t0), to_string(_spec.flow.linear.method),
                 _spec.linear_auto ? " (solver.linear = \"auto\")" : "");
  logger()->info("{}", _spec.flow.describe());
  if (_spec.consolidation)
    _history = std::make_unique<ConsolidationHistory>(MPI_COMM_SELF, *_spec.consolidation,
                                                      _spec.consolidation_start);
  _forces = std::make_unique<io::CsvTable>(
      _comm, _results->staged("forces.csv"),
      std::vector<std::string>{"t", "U_x", "U_y", "F_x", "F_y", "F_x_per_length",
                               "F_y_per_length", "p_eff_pipe", "yield_stress_pipe",
                               "viscosity_pipe", "newton_iterations", "krylov_iterations",
                               "seconds"});
  _profile = std::make_unique<io::CsvTable>(
      _comm, _results->staged("force_profile.csv"),
      std::vector<std::string>{"t", "z_begin", "z_end", "F_x_per_length", "F_y_per_length"});
  if (_spec.xdmf)
  {
    _xdmf = std::make_unique<dolfinx::io::XDMFFile>(_comm, _results->staged("fields.xdmf"), "w");
    _xdmf->write_mesh(*domain.mesh);
  }
}

void BoxRun::write_fields(double t)
{
  const auto w = _flow->solution();
  auto u = w->sub(0).collapse();
  u.name = "velocity";
  auto p = w->sub(1).collapse();
  p.name = "pressure";
  _xdmf->write_function(u, t);
  _xdmf->write_function(p, t);
  for (const auto* f : {&_flow->viscosity(), &_flow->yield_stress()})
    _xdmf->write_function(*f, t);
}

void BoxRun::step(double t)
{
  const auto t0 = Clock::now();
  const meshing::BoxGeometry& g = _spec.geometry;
  if (_history)
    _history->advance_to(t);
  const EnhancedBingham rheology(_spec.rheology);
  // Eqs. (4)-(7) with p' at the node's depth below the surface y = height.
  _flow->set_rheology(
      [&](double, double y, double)
      {
        const double p = p_eff(g.height - y, t);
        return std::array{rheology.viscosity(p), rheology.yield_stress(p)};
      });
  const std::array<double, 2> U = {_spec.velocity[0].at(t), _spec.velocity[1].at(t)};
  _flow->set_pipe_velocity(U);
  const Flow3DStats stats = _flow->solve();
  const double seconds = seconds_since(t0);
  _t_flow += seconds;
  _newton += stats.newton_iterations;
  _krylov += stats.krylov_iterations;
  _warm += stats.warm;
  const std::array<double, 2> F = _flow->pipe_force();
  const double p_pipe = p_eff(g.height - g.pipe_y, t);
  _forces->write(_forces->row()
                     .set("t", t)
                     .set("U_x", U[0])
                     .set("U_y", U[1])
                     .set("F_x", F[0])
                     .set("F_y", F[1])
                     .set("F_x_per_length", F[0] / g.pipe_length)
                     .set("F_y_per_length", F[1] / g.pipe_length)
                     .set("p_eff_pipe", p_pipe)
                     .set("yield_stress_pipe", rheology.yield_stress(p_pipe))
                     .set("viscosity_pipe", rheology.viscosity(p_pipe))
                     .set("newton_iterations", stats.newton_iterations)
                     .set("krylov_iterations", double(stats.krylov_iterations))
                     .set("seconds", seconds));
  _F_last = F;
  _t_last = t;
  _F_max = std::max(_F_max, std::hypot(F[0], F[1]));
  ++_steps;
  if (t >= _next_output - 1e-9 * _spec.output_interval or t >= _spec.end_time)
  {
    // The slices' forces are sums of nodal reactions: a slice thinner than
    // the elements along the pipe would catch no node or two. At most one
    // slice per pipe element size (pi D / pipe_segments).
    const auto [z0, z1] = _flow->domain().pipe_z;
    const double h = M_PI * g.pipe_diameter / g.pipe_segments;
    const int slices = std::clamp(int(std::floor((z1 - z0) / h)), 1, _spec.profile_slices);
    for (const ForceSlice& s : _flow->force_profile(slices))
      _profile->write(_profile->row()
                          .set("t", t)
                          .set("z_begin", s.z0)
                          .set("z_end", s.z1)
                          .set("F_x_per_length", s.force[0] / (s.z1 - s.z0))
                          .set("F_y_per_length", s.force[1] / (s.z1 - s.z0)));
    if (_xdmf)
      write_fields(t);
    _next_output += _spec.output_interval;
  }
  logger()->info("t = {:.4g} s  U = ({:.4g}, {:.4g}) mm/s  F = ({:.5g}, {:.5g}) N = ({:.5g}, "
                 "{:.5g}) N/m  p' = {:.4g} Pa  {} {}{}, Krylov {}  {:.1f} s",
                 t, 1e3 * U[0], 1e3 * U[1], F[0], F[1], F[0] / g.pipe_length,
                 F[1] / g.pipe_length, p_pipe,
                 flow_method_traits(_spec.flow.method).iterations, stats.newton_iterations,
                 stats.warm ? " (warm)" : "", stats.krylov_iterations, seconds);
}

void BoxRun::loop()
{
  const double dt = _spec.time_step, end = _spec.end_time;
  const int n = int(std::ceil(end / dt - 1e-9));
  for (int k = 0; k <= n; ++k)
  {
    const double t = std::min(k * dt, end);
    try
    {
      step(t);
    }
    catch (const std::exception& e)
    {
      _failure = fmt::format("step at t = {} s failed: {}", t, e.what());
      logger()->error("{}", _failure);
      _code = 2;
      return;
    }
    io::work_unit_done();
    if (int sig = io::stop_requested(_comm))
    {
      _interrupted = sig;
      logger()->warn("{}: stopping after t = {} s; the steps done are written",
                     io::signal_name(sig), t);
      return;
    }
  }
}

int BoxRun::finish()
{
  if (_xdmf)
  {
    _xdmf->close();
    _xdmf.reset();
    io::merge_xdmf_time_series(_comm, _results->staged("fields.xdmf"));
  }
  _forces.reset();
  _profile.reset();
  const meshing::BoxGeometry& g = _spec.geometry;
  io::Summary s;
  s.set("scene", _name)
      .set("dimension", 3)
      .set("ranks", _ranks)
      .set("cells", _cells)
      .set("unknowns", _flow ? _flow->num_dofs() : 0)
      .set("method", std::string(flow_method_traits(_spec.flow.method).key))
      .set("linear_solver",
           to_string(_flow ? _flow->parameters().linear.method : _spec.flow.linear.method))
      .set("steps", _steps)
      .set("completed", _code == 0 and _interrupted == 0)
      .set("end_time", _t_last)
      .set("newton_iterations", _newton)
      .set("krylov_iterations", _krylov)
      .set("warm_starts", _warm)
      .set("force.final_x", _F_last[0])
      .set("force.final_y", _F_last[1])
      .set("force.final_x_per_length", _F_last[0] / g.pipe_length)
      .set("force.final_y_per_length", _F_last[1] / g.pipe_length)
      .set("force.max", _F_max)
      .set("time.flow", _t_flow)
      .set("time.wall", seconds_since(_start));
  if (!_failure.empty())
    s.set("failure", _failure);
  s.write(_comm, _results->staged("summary.toml"),
          {"liquepipe run (3D box): " + _scene.file()});
  _results->commit();
  logger()->info("results in {} ({} steps, {:.1f} s)", _dir.string(), _steps,
                 seconds_since(_start));
  if (_options.plots)
    io::run_plot(_comm, "box", _dir, _options.quiet());
  return _interrupted ? 128 + _interrupted : _code;
}
} // namespace

int run_box(MPI_Comm comm, const CommonOptions& options)
{
  io::catch_interrupts();
  BoxRun run(comm, options);
  run.set_up();
  run.loop();
  return run.finish();
}

} // namespace liquepipe::app
