// liquepipe drag: steady Bingham flow around a pipe moving at prescribed
// speeds (or a sweep of Bingham numbers or regularisation values), on the
// scene's mesh or on a mesh sequence (coarser meshes first, or adaptive
// meshes). read (scene/DragScene) → mesh → one case at a time → drag.csv,
// levels.csv, verify.csv, fields → plots.
#include "app/commands.h"
#include "common/Clock.h"

#include "flow/FlowSolver.h"
#include "flow/MeshAdaptation.h"
#include "flow/Verification.h"
#include "format/CsvTable.h"
#include "format/Results.h"
#include "format/XdmfTimeSeries.h"
#include "scene/DragScene.h"
#include "scene/FlowScene.h"
#include "scene/Scene.h"

#include <chrono>
#include <cmath>
#include <limits>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/io/XDMFFile.h>
#include <dolfinx/mesh/Mesh.h>
#include <dolfinx/mesh/Topology.h>
#include <fmt/format.h>

namespace liquepipe::app
{
namespace
{
namespace fs = std::filesystem;

/// A case's solution: on the shared solver, or on the last mesh of its
/// sequence (and, for exact yield, ALG2 on that mesh).
struct Solved
{
  FlowSolver* flow = nullptr;
  FlowSolveStats stats;
  SequencedSolve sequence;
  std::unique_ptr<FlowSolver> exact;
  int final_iterations = 0;
};

class DragCommand
{
public:
  DragCommand(MPI_Comm comm, const CommonOptions& options)
      : _comm(comm), _options(options), _scene(io::Scene::from_file(options.scene_file)),
        _s(io::read_drag(_scene))
  {
    int ranks;
    MPI_Comm_size(comm, &ranks);
    io::check_lu_package(_scene.file(), _s.flow, ranks);
    _dir = options.out_dir ? *options.out_dir : fs::path("results") / _s.name;
  }

  void set_up();
  void open_results();
  /// @return the number of cases done (fewer if interrupted)
  std::size_t run_cases();
  int finish(std::size_t done);

private:
  MPI_Comm _comm;
  const CommonOptions& _options;
  io::Scene _scene;
  io::DragSpec _s;
  fs::path _dir;
  meshing::Domain _domain;
  MeshBuilder _build;
  std::unique_ptr<FlowSolver> _shared; ///< without a mesh sequence: one solver, warm starts
  std::unique_ptr<io::ResultsDirectory> _results;
  std::unique_ptr<io::CsvTable> _table, _levels, _verify;
  std::unique_ptr<dolfinx::io::XDMFFile> _file;
  int _failures = 0, _warnings = 0, _interrupted = 0;
  Clock::time_point _start = Clock::now();

  bool sequenced() const { return _s.sequence.active() or _options.verify; }
  bool adapted() const { return _s.sequence.adapt_cycles > 0; }
  bool exact_yield() const { return flow_method_traits(_s.flow.method).exact_yield; }
  double diameter() const { return _s.domain.pipe_diameter(); }
  /// -(F - F_hydrostatic) . e: the drag along the motion [N/m].
  double drag_of(const std::array<double, 2>& F) const
  {
    const auto Fh = hydrostatic_force(_s.flow.density, diameter(), _s.flow.gravity);
    return -((F[0] - Fh[0]) * _s.direction[0] + (F[1] - Fh[1]) * _s.direction[1]);
  }
  CaseSetup setup_of(const io::DragCase& c) const;
  Solved solve(std::size_t k);
  void write(std::size_t k, Solved& solved);
  void write_fields(std::size_t k, FlowSolver& flow);
  void verify(std::size_t k, Solved& solved);
};

CaseSetup DragCommand::setup_of(const io::DragCase& c) const
{
  return [this, c](FlowSolver& f)
  {
    f.set_uniform_rheology(_s.fluid.viscosity, c.yield_stress);
    f.set_pipe_velocity({c.speed * _s.direction[0], c.speed * _s.direction[1]});
    f.set_regularization_parameter(c.regularization);
  };
}

void DragCommand::set_up()
{
  auto log = logger();
  log->info("liquepipe drag: scene '{}' from {}", _s.name, _options.scene_file.string());
  log->info("{}", _s.flow.describe());
  log->info("{}{}", _s.sequence.describe(),
            _options.verify
                ? (exact_yield()
                       ? fmt::format("; --verify: coarser and finer mesh (exact yield: no "
                                     "regularisation error), tolerance {:g}",
                                     _options.verify_tolerance)
                       : fmt::format("; --verify: coarser and finer mesh, {:g}x sharper "
                                     "regularisation, tolerance {:g}",
                                     verify_sharpening, _options.verify_tolerance))
                : std::string());
  const auto t0 = Clock::now();
  _domain = io::build_domain(_comm, _s.domain);
  const double mesh_seconds = seconds_since(t0);
  if (!sequenced())
    _shared = make_flow_solver(_domain, _s.flow);
  // A sequence builds its solvers per mesh (their unknowns are logged per
  // level): the scene's mesh is described by its cells.
  const std::string size
      = _shared ? fmt::format("{} unknowns (P2/P1)", _shared->num_dofs())
                : fmt::format("{} cells", _domain.mesh->topology().index_map(2)->size_global());
  log->info("{} mesh: D = {} m, {}, meshed in {:.2f} s; {} case(s); output to {}",
            _s.domain.kind, diameter(), size, mesh_seconds, _s.cases.size(), _dir.string());
  _build = [this](double factor, const SizeMap* map)
  { return io::build_domain(_comm, _s.domain, factor, map); };
}

void DragCommand::open_results()
{
  _results = std::make_unique<io::ResultsDirectory>(_comm, _dir);
  io::write_text(_comm, _results->staged("scene.toml"), _scene.resolved_text());
  _table = std::make_unique<io::CsvTable>(
      _comm, _results->staged("drag.csv"),
      std::vector<std::string>{"U", "Fx", "Fy", "F_drag", "Bi", "newton_iterations",
                               "wall_time", "Fx_traction", "Fy_traction", "F_drag_traction",
                               "tau_y", "eta", "regularization", "stages", "converged",
                               "dissipation", "unknowns", "final_newton_iterations",
                               "meshes"});
  if (_s.sequence.active())
    _levels = std::make_unique<io::CsvTable>(
        _comm, _results->staged("levels.csv"),
        std::vector<std::string>{"case", "level", "kind", "unknowns", "cells", "F_drag",
                                 "newton_iterations", "converged", "solve_time", "mesh_time",
                                 "transfer_time", "indicator_sum"});
  if (_options.verify)
    _verify = std::make_unique<io::CsvTable>(
        _comm, _results->staged("verify.csv"),
        std::vector<std::string>{"case", "U", "Bi", "F_drag", "unknowns", "F_drag_coarser",
                                 "unknowns_coarser", "F_drag_finer", "unknowns_finer",
                                 "observed_rate", "F_drag_sharper", "regularization_sharper",
                                 "mesh_error", "regularization_error", "error_estimate",
                                 "relative_error_estimate", "F_drag_extrapolated",
                                 "tolerance", "within_tolerance", "wall_time"});
  // One file for all cases on the scene's mesh. Adapted meshes differ per
  // case, and dolfinx's XDMF functions refer to the file's mesh: one file
  // per case then (write_fields).
  if (_s.xdmf and !adapted())
  {
    _file = std::make_unique<dolfinx::io::XDMFFile>(_comm, _results->staged("fields.xdmf"), "w");
    _file->write_mesh(*_domain.mesh);
  }
}

/// One case: on the shared solver (warm from the last case), or on its own
/// mesh sequence; with exact yield, ALG2 on the sequence's final mesh (the
/// augmented Lagrangian has no error indicator: the regularised solver
/// finds the meshes, with the slip lines in the same places).
Solved DragCommand::solve(std::size_t k)
{
  const io::DragCase& c = _s.cases[k];
  const CaseSetup setup = setup_of(c);
  Solved s;
  if (!sequenced())
  {
    s.flow = _shared.get();
    setup(*s.flow);
    s.stats = s.flow->solve();
    s.final_iterations = s.stats.newton_iterations;
    return s;
  }
  auto progress = [&](const MeshLevel& L)
  {
    logger()->info("  case {}, {} mesh: {} unknowns, F_drag = {:.6g} N/m, {} Newton "
                   "iterations{}, {:.2f} s solve, {:.2f} s mesh, {:.2f} s transfer",
                   k + 1, L.kind, L.unknowns, drag_of(L.reaction), L.stats.newton_iterations,
                   L.stats.converged ? "" : " (not converged)", L.stats.seconds,
                   L.mesh_seconds, L.transfer_seconds);
  };
  FlowParameters regularised = _s.flow;
  regularised.method = FlowMethod::regularized_newton;
  // With exact yield the final mesh is solved by the exact method from
  // rest: a regularised solve there would only be thrown away. Kept for
  // --verify, whose finer mesh comes from that solve's indicator.
  const bool regularised_final = !exact_yield() or _options.verify;
  s.sequence = solve_sequence(_build, _domain, regularised, _s.sequence, setup, progress,
                              regularised_final);
  s.flow = s.sequence.flow.get();
  s.stats = s.sequence.levels.back().stats;
  s.final_iterations = s.stats.newton_iterations;
  s.stats.newton_iterations = s.sequence.total_iterations();
  for (std::size_t l = 0; l + 1 < s.sequence.levels.size(); ++l)
    s.stats.seconds += s.sequence.levels[l].stats.seconds;
  if (!exact_yield())
    return s;
  // The sequence's time counts; its iterations are Newton's, the final ones the exact method's.
  s.exact = make_flow_solver(s.sequence.domain, _s.flow);
  setup(*s.exact);
  // A method that takes another's flow (the interior point) starts from the
  // sequence's last regularised flow: its velocity on the final mesh, the
  // cones cold (plastic_limit_exact.toml: 24 -> 21 iterations, 0.977 of the
  // process wall, the same force to 6 digits). ALG2 starts from rest.
  if (s.exact->guesses_from_other_methods())
    try
    {
      s.exact->initial_guess_from(*s.flow);
    }
    catch (const std::runtime_error& e)
    {
      // (thrown on every rank alike, as in a remesh's transfer)
      logger()->warn("  case {}: the regularised flow did not transfer to the final mesh "
                     "({}); the interior point starts from rest",
                     k + 1, e.what());
      s.exact->reset();
      setup(*s.exact);
    }
  const double sequence_seconds = s.stats.seconds;
  s.stats = s.exact->solve();
  logger()->info("  case {}, exact yield on the final mesh: {} unknowns, F_drag = {:.6g} N/m, "
                 "{} {} iterations{}, {:.2f} s (mesh sequence {:.2f} s)",
                 k + 1, s.exact->num_dofs(), drag_of(s.exact->pipe_force().reaction),
                 s.stats.newton_iterations, s.exact->iteration_name(),
                 s.stats.converged ? "" : " (not converged)",
                 s.stats.seconds, sequence_seconds);
  s.final_iterations = s.stats.newton_iterations;
  if (!regularised_final)
  {
    // The final level (made, not solved, by the sequence) is the exact solve.
    MeshLevel& final_level = s.sequence.levels.back();
    final_level.stats = s.stats;
    final_level.reaction = s.exact->pipe_force().reaction;
    final_level.unknowns = s.exact->num_dofs();
  }
  s.stats.seconds += sequence_seconds;
  s.flow = s.exact.get();
  return s;
}

void DragCommand::write(std::size_t k, Solved& s)
{
  const io::DragCase& c = _s.cases[k];
  if (!s.stats.converged)
  {
    ++_failures;
    logger()->warn("case {}: not converged ({}); row written with converged = 0", k + 1,
                   s.stats.message);
  }
  const PipeForce f = s.flow->pipe_force();
  const double D = diameter(), eta = _s.fluid.viscosity;
  const double Bi = c.speed > 0 ? c.yield_stress * D / (eta * c.speed)
                                : std::numeric_limits<double>::infinity();
  const double F_drag = drag_of(f.reaction);
  _table->write(_table->row()
                    .set("U", c.speed).set("Fx", f.reaction[0]).set("Fy", f.reaction[1])
                    .set("F_drag", F_drag).set("Bi", Bi)
                    .set("newton_iterations", s.stats.newton_iterations)
                    .set("wall_time", s.stats.seconds).set("Fx_traction", f.traction[0])
                    .set("Fy_traction", f.traction[1]).set("F_drag_traction", drag_of(f.traction))
                    .set("tau_y", c.yield_stress).set("eta", eta)
                    .set("regularization", s.stats.final_parameter).set("stages", s.stats.stages)
                    .set("converged", s.stats.converged).set("dissipation", s.flow->dissipation())
                    .set("unknowns", double(s.flow->num_dofs()))
                    .set("final_newton_iterations", s.final_iterations)
                    .set("meshes", double(std::max<std::size_t>(1, s.sequence.levels.size()))));
  for (std::size_t l = 0; _levels and l < s.sequence.levels.size(); ++l)
  {
    const MeshLevel& L = s.sequence.levels[l];
    _levels->write(_levels->row()
                       .set("case", double(k + 1)).set("level", double(l + 1))
                       .set("kind", L.kind == "coarse" ? 0.0 : L.kind == "adapted" ? 1.0 : 2.0)
                       .set("unknowns", double(L.unknowns)).set("cells", double(L.cells))
                       .set("F_drag", drag_of(L.reaction))
                       .set("newton_iterations", L.stats.newton_iterations)
                       .set("converged", L.stats.converged).set("solve_time", L.stats.seconds)
                       .set("mesh_time", L.mesh_seconds).set("transfer_time", L.transfer_seconds)
                       .set("indicator_sum", L.indicator_sum));
  }
  logger()->info("case {}/{}: U = {:.4g} m/s, Bi = {:.4g}: F = ({:.6g}, {:.6g}) N/m, F_drag = "
                 "{:.6g} N/m = {:.4f} tau_y D; {} unknowns, {} {} iterations ({} on the final "
                 "mesh) in {} stage(s), {:.2f} s",
                 k + 1, _s.cases.size(), c.speed, Bi, f.reaction[0], f.reaction[1], F_drag,
                 c.yield_stress > 0 ? F_drag / (c.yield_stress * D) : 0.0, s.flow->num_dofs(),
                 s.stats.newton_iterations, s.flow->iteration_name(),
                 s.final_iterations, s.stats.stages, s.stats.seconds);
  write_fields(k, *s.flow);
}

/// The case's fields: into the shared file, or (adapted meshes) into a file
/// of its own: fields.xdmf for the last case (the one `liquepipe_tools.plot drag` draws),
/// fields_case<k>.xdmf for the others.
void DragCommand::write_fields(std::size_t k, FlowSolver& flow)
{
  if (_file)
    for (auto& field : flow.output_fields())
      _file->write_function(*field, double(k));
  if (!(_s.xdmf and adapted()))
    return;
  const std::string name = k + 1 == _s.cases.size() ? std::string("fields.xdmf")
                                                    : fmt::format("fields_case{}.xdmf", k + 1);
  dolfinx::io::XDMFFile case_file(_comm, _results->staged(name), "w");
  case_file.write_mesh(*flow.mesh());
  for (auto& field : flow.output_fields())
    case_file.write_function(*field, double(k));
  case_file.close();
  io::merge_xdmf_time_series(_comm, _results->staged(name));
}

void DragCommand::verify(std::size_t k, Solved& s)
{
  const io::DragCase& c = _s.cases[k];
  const auto t0 = Clock::now();
  const double F_drag = drag_of(s.flow->pipe_force().reaction);
  const ForceVerification v = verify_force(
      *s.flow, s.sequence.domain.mesh ? s.sequence.domain : _domain, _build, s.sequence,
      _s.sequence, _s.flow, setup_of(c), c.regularization,
      [this](const std::array<double, 2>& F) { return drag_of(F); },
      [k](const std::string& m) { logger()->info("  case {} {}", k + 1, m); });
  const ErrorEstimate& e = v.estimate;
  const double rel = std::abs(e.error) / std::abs(F_drag);
  const bool ok = rel <= _options.verify_tolerance;
  const double Bi = c.speed > 0 ? c.yield_stress * diameter() / (_s.fluid.viscosity * c.speed)
                                : std::numeric_limits<double>::infinity();
  _verify->write(_verify->row()
                     .set("case", double(k + 1)).set("U", c.speed).set("Bi", Bi)
                     .set("F_drag", F_drag).set("unknowns", double(s.flow->num_dofs()))
                     .set("F_drag_coarser", v.coarser.value).set("unknowns_coarser", v.coarser.unknowns)
                     .set("F_drag_finer", v.finer.value).set("unknowns_finer", v.finer.unknowns)
                     .set("observed_rate", e.rate).set("F_drag_sharper", v.F_sharper)
                     .set("regularization_sharper", v.sharper_regularization)
                     .set("mesh_error", e.mesh_error).set("regularization_error", e.regularization_error)
                     .set("error_estimate", e.error).set("relative_error_estimate", rel)
                     .set("F_drag_extrapolated", F_drag - e.error)
                     .set("tolerance", _options.verify_tolerance).set("within_tolerance", ok)
                     .set("wall_time", seconds_since(t0)));
  logger()->info("verify case {}: F_drag = {:.6g} N/m; coarser mesh ({} unknowns) {:.6g}, finer "
                 "({} unknowns) {:.6g}, observed rate {:.2f}{}; {}",
                 k + 1, F_drag, v.coarser.unknowns, v.coarser.value, v.finer.unknowns,
                 v.finer.value, e.rate,
                 e.rate_observed ? ""
                 : v.coarser.unknowns > 0 ? " (assumed: not monotone)"
                                          : " (assumed: no coarser mesh of this method)",
                 exact_yield() ? std::string("exact yield: no regularisation error")
                               : fmt::format("regularisation {:.4g} -> {:.6g}",
                                             v.sharper_regularization, v.F_sharper));
  logger()->info("verify case {}: estimated error {:+.3g} N/m ({:.2g} %: mesh {:+.3g}, "
                 "regularisation {:+.3g}); extrapolated F_drag = {:.6g} N/m",
                 k + 1, e.error, 100 * rel, e.mesh_error, e.regularization_error, F_drag - e.error);
  if (!ok)
  {
    ++_warnings;
    logger()->warn("verify case {}: the estimated error {:.2g} % exceeds the tolerance {:.2g} "
                   "%: refine the mesh (domain.pipe_segments, domain.far_size, or "
                   "adaptivity.cycles / target_unknowns){}",
                   k + 1, 100 * rel, 100 * _options.verify_tolerance,
                   exact_yield() ? "" : " or sharpen the regularisation");
  }
}

std::size_t DragCommand::run_cases()
{
  for (std::size_t k = 0; k < _s.cases.size(); ++k)
  {
    if ((_interrupted = io::stop_requested(_comm)))
    {
      logger()->warn("interrupted by {} after {} of {} case(s): drag.csv holds the cases done",
                     io::signal_name(_interrupted), k, _s.cases.size());
      return k;
    }
    Solved s = solve(k);
    write(k, s);
    if (_options.verify)
      verify(k, s);
    io::work_unit_done(); // --stop-after-cases
  }
  return _s.cases.size();
}

int DragCommand::finish(std::size_t done)
{
  if (_file)
  {
    _file->close();
    io::merge_xdmf_time_series(_comm, _results->staged("fields.xdmf"));
  }
  _table.reset();
  _levels.reset();
  _verify.reset();
  _results->commit();
  if (_s.plots and _options.plots)
    io::run_plot(_comm, "drag", _dir, _options.quiet());
  if (_interrupted)
  {
    logger()->warn("stopped by {}: {} of {} case(s) done, results in {}",
                   io::signal_name(_interrupted), done, _s.cases.size(), _dir.string());
    return 128 + _interrupted;
  }
  logger()->info("done: {} case(s), {} failed{}; total {:.2f} s; results in {}", _s.cases.size(),
                 _failures,
                 _options.verify ? fmt::format(", {} above the verify tolerance", _warnings)
                                 : std::string(),
                 seconds_since(_start), _dir.string());
  return _failures == 0 ? 0 : 2;
}
} // namespace

int drag(MPI_Comm comm, const CommonOptions& options)
{
  DragCommand command(comm, options); // read and check everything before meshing
  command.set_up();
  command.open_results();
  // SIGINT/SIGTERM: the case in progress finishes, the cases done are
  // committed, then exit 128 + signal.
  io::catch_interrupts();
  const std::size_t done = command.run_cases();
  return command.finish(done);
}

} // namespace liquepipe::app
