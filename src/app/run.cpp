// liquepipe run: the coupled problem of a rigid pipe in re-consolidating
// liquefied sand (PipeSoilInteraction: flow, consolidation, rheology, mesh,
// pipe). read (scene/RunScene) → set up (or restart from a checkpoint) →
// the time loop (pipe.csv, fields.xdmf, checkpoints, progress lines) →
// --verify → summary.toml → report → plots.
#include "app/commands.h"
#include "common/Clock.h"
#include "consolidation/ConsolidationParameters.h"
#include "flow/Verification.h"
#include "format/CsvTable.h"
#include "format/Results.h"
#include "format/StateArchive.h"
#include "format/Summary.h"
#include "format/XdmfTimeSeries.h"
#include "pipe/FieldsFile.h"
#include "pipe/PipeSoilInteraction.h"
#include "pipe/PipeTable.h"
#include "scene/BoxScene.h"
#include "scene/FlowScene.h"
#include "scene/RunScene.h"
#include "scene/Scene.h"

#include <chrono>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <limits>
#include <fstream>
#include <sstream>

#include <dolfinx/io/XDMFFile.h>
#include <dolfinx/mesh/Mesh.h>
#include <fmt/format.h>
#include <toml++/toml.h>

namespace liquepipe::app
{

namespace
{
namespace fs = std::filesystem;

/// The loop's own counters, checkpointed by name (loop.<name>) with the
/// solver state so that a restarted run continues them.
struct LoopCounters
{
  int steps = 0, rejected = 0, remeshes = 0, outputs = 0;
  double t_flow = 0, t_output = 0, max_speed = 0, next_output = 0;
  /// Drag statistics of a prescribed motion (NaN: nothing measured): the
  /// force at the first step at full speed, the largest, and the largest
  /// force jump at a remesh.
  double F_start = std::nan(""), F_max = 0, max_jump = std::nan("");

  void save(io::StateArchive& a) const
  {
    for (auto& [name, v] : named())
      a.put("loop." + name, v);
  }
  void load(const io::StateArchive& a)
  {
    steps = int(a.scalar("loop.steps"));
    rejected = int(a.scalar("loop.rejected"));
    remeshes = int(a.scalar("loop.remeshes"));
    outputs = int(a.scalar("loop.outputs"));
    t_flow = a.scalar("loop.t_flow");
    t_output = a.scalar("loop.t_output");
    max_speed = a.scalar("loop.max_speed");
    next_output = a.scalar("loop.next_output");
    F_start = a.scalar("loop.F_start");
    F_max = a.scalar("loop.F_max");
    max_jump = a.scalar("loop.max_jump");
  }

private:
  std::vector<std::pair<std::string, double>> named() const
  {
    return {{"steps", steps},         {"rejected", rejected},   {"remeshes", remeshes},
            {"outputs", outputs},     {"t_flow", t_flow},       {"t_output", t_output},
            {"max_speed", max_speed}, {"next_output", next_output}, {"F_start", F_start},
            {"F_max", F_max},         {"max_jump", max_jump}};
  }
};

/// What `run --restart DIR` continues from: the checkpoint of the run in DIR.
struct RestartPoint
{
  io::StateArchive state;
  double time = 0;
  int steps = 0;
  std::vector<std::string> pipe_rows; ///< rank 0: pipe.csv rows up to `time`
  std::optional<io::XdmfEarlierSteps> fields;
};

/// A scene value as text: numbers in their shortest exact form (0.4, not
/// toml++'s 0.40000000000000002), lists entry by entry.
std::string value_text(const toml::node& node)
{
  if (auto d = node.as_floating_point())
    return fmt::format("{}", d->get());
  if (auto a = node.as_array())
  {
    std::string text = "[";
    for (std::size_t i = 0; i < a->size(); ++i)
      text += (i ? ", " : "") + value_text(*a->get(i));
    return text + "]";
  }
  std::ostringstream v;
  node.visit([&v](auto&& n) { v << n; });
  return v.str();
}

/// The resolved scene's values by dotted key (`name` for parse errors),
/// time.end_time left out: a restart may run on to a later end time;
/// everything else must be the run's own.
std::map<std::string, std::string> comparable_values(const std::string& text,
                                                     const std::string& name)
{
  toml::table t;
  try
  {
    t = toml::parse(text, name);
  }
  catch (const toml::parse_error& e)
  {
    throw std::runtime_error(name + " is not valid TOML: " + std::string(e.description()));
  }
  std::map<std::string, std::string> values;
  std::function<void(const toml::table&, const std::string&)> walk
      = [&](const toml::table& table, const std::string& prefix)
  {
    for (auto&& [k, node] : table)
    {
      const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
      if (auto sub = node.as_table())
        walk(*sub, key);
      else
        values[key] = value_text(node);
    }
  };
  walk(t, "");
  values.erase("time.end_time");
  return values;
}

std::string read_file(const fs::path& file)
{
  std::ifstream in(file);
  if (!in)
    throw std::runtime_error("cannot read '" + file.string() + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// checkpoint.toml of DIR: it must exist, be the same scene (but the end
/// time) and the same number of ranks.
void check_restart_scene(MPI_Comm comm, const fs::path& dir, const io::Scene& scene,
                         RestartPoint& r)
{
  int ranks;
  MPI_Comm_size(comm, &ranks);
  const fs::path meta = dir / "checkpoint.toml";
  if (!fs::exists(meta))
    throw std::runtime_error(
        "--restart " + dir.string() + ": no checkpoint there (" + meta.string()
        + " is missing). A run writes one at every output time and when it is "
          "interrupted (SIGINT/SIGTERM), unless output.checkpoints = false; a "
          "killed run (SIGKILL) leaves its partial results in "
        + (dir / ".incomplete").string() + " without one");
  toml::table t;
  try
  {
    t = toml::parse_file(meta.string());
  }
  catch (const toml::parse_error& e)
  {
    throw std::runtime_error(meta.string() + " is not valid TOML: " + std::string(e.description()));
  }
  r.time = t["time"].value_or(-1.0);
  r.steps = t["steps"].value_or(-1);
  const int written = t["ranks"].value_or(0);
  if (written != ranks)
    throw std::runtime_error(fmt::format(
        "--restart {}: the checkpoint was written by {} MPI rank(s), this run has {}: "
        "restart with mpirun -np {} (the mesh partition must be the same)",
        dir.string(), written, ranks, written));
  const fs::path run_scene = dir / "scene.toml";
  const auto was = comparable_values(read_file(run_scene), run_scene.string());
  const auto now = comparable_values(scene.resolved_text(), scene.file());
  if (was != now)
  {
    // The first differing key (dotted, in sorted order), absent on one side or not.
    std::set<std::string> keys;
    for (auto& m : {&was, &now})
      for (auto& [k, v] : *m)
        keys.insert(k);
    auto value = [](const std::map<std::string, std::string>& m, const std::string& k)
    { return m.count(k) ? m.at(k) : std::string("<absent>"); };
    std::string key;
    for (auto& k : keys)
      if (value(was, k) != value(now, k))
      {
        key = k;
        break;
      }
    throw std::runtime_error(fmt::format(
        "--restart {}: {} is not the scene of that run: key '{}' = {} here, {} in the run "
        "({}); only time.end_time may change. Restart with {}",
        dir.string(), scene.file(), key, value(now, key), value(was, key), run_scene.string(),
        run_scene.string()));
  }
}

/// pipe.csv of DIR up to the checkpoint (rank 0; a problem is reported on
/// every rank, all must stop).
void read_restart_rows(MPI_Comm comm, const fs::path& dir, const std::string& header,
                       RestartPoint& r)
{
  int rank;
  MPI_Comm_rank(comm, &rank);
  std::string problem;
  if (rank == 0)
  {
    std::ifstream in(dir / "pipe.csv");
    std::string line;
    if (!in or !std::getline(in, line) or line != header)
      problem = "--restart " + dir.string() + ": pipe.csv is missing or has other columns";
    while (problem.empty() and std::getline(in, line))
    {
      const double t_row = std::strtod(line.c_str(), nullptr);
      if (t_row > r.time * (1 + 1e-10))
        break;
      r.pipe_rows.push_back(line);
    }
    if (problem.empty() and int(r.pipe_rows.size()) != r.steps)
      problem = fmt::format("--restart {}: pipe.csv has {} steps up to t = {:.9g} s, the "
                            "checkpoint {}",
                            dir.string(), r.pipe_rows.size(), r.time, r.steps);
  }
  int n = int(problem.size());
  MPI_Bcast(&n, 1, MPI_INT, 0, comm);
  if (n > 0)
  {
    problem.resize(n);
    MPI_Bcast(problem.data(), n, MPI_CHAR, 0, comm);
    throw std::runtime_error(problem);
  }
}

RestartPoint read_restart(MPI_Comm comm, const fs::path& dir, const io::Scene& scene, bool xdmf)
{
  int rank;
  MPI_Comm_rank(comm, &rank);
  RestartPoint r;
  check_restart_scene(comm, dir, scene, r);
  r.state = io::StateArchive::load(dir / fmt::format("checkpoint.rank{}.bin", rank));
  if (r.state.scalar("run.time") != r.time)
    throw std::runtime_error("--restart " + dir.string() + ": " + (dir / "checkpoint.toml").string()
                             + " and the checkpoint files are of different times "
                               "(a run killed while writing them?)");
  std::string header;
  for (auto& c : pipe_table_columns())
    header += (header.empty() ? "" : ",") + c;
  read_restart_rows(comm, dir, header, r);
  if (xdmf and fs::exists(dir / "fields.xdmf") and fs::exists(dir / "fields.h5"))
  {
    int part = 1;
    while (fs::exists(dir / fmt::format("fields_part{}.h5", part)))
      ++part;
    r.fields = io::XdmfEarlierSteps{dir / "fields.xdmf", r.time, "fields.h5",
                                    fmt::format("fields_part{}.h5", part)};
  }
  return r;
}

/// A run in progress.
class RunCommand
{
public:
  RunCommand(MPI_Comm comm, const CommonOptions& options);
  void announce() const;
  void set_up();
  void open_results();
  void loop();
  void verify();
  void write_summary();
  int report();

private:
  MPI_Comm _comm;
  const CommonOptions& _options;
  int _rank = 0, _ranks = 1;
  io::Scene _scene;
  std::string _name;
  io::RunSpec _spec;
  fs::path _dir;
  std::optional<RestartPoint> _restart;
  std::unique_ptr<PipeSoilInteraction> _sim;
  std::unique_ptr<io::ResultsDirectory> _results;
  std::unique_ptr<io::CsvTable> _table;
  std::unique_ptr<FieldsFile> _fields;
  LoopCounters _c;
  StepRecord _last;
  double _checkpoint_time = -1;
  std::int64_t _unknowns = 0;
  int _interrupted = 0, _code = 0;
  std::string _failure;
  Clock::time_point _start = Clock::now();

  bool dragging() const { return _sim->pipe().motion().prescribed_motion(); }
  std::string_view iteration_kind() const { return _sim->flow().iteration_name(); }
  void record(const StepRecord& rec);
  void write_fields(double t);
  void write_checkpoint();
  void progress(const StepRecord& rec, Clock::time_point t_loop, Clock::time_point& last);
  double rerun(const io::RunSpec& s, const std::string& label, std::int64_t& unknowns) const;
};

RunCommand::RunCommand(MPI_Comm comm, const CommonOptions& options)
    : _comm(comm), _options(options), _scene(io::Scene::from_file(options.scene_file))
{
  MPI_Comm_rank(comm, &_rank);
  MPI_Comm_size(comm, &_ranks);
  // Read and validate everything before meshing or touching the results.
  _name = io::read_scene_name(_scene);
  _spec = io::read_run(_scene);
  _scene.check_no_unknown_keys();
  io::check_lu_package(_scene.file(), _spec.flow, _ranks);
  if (const auto w = io::ignored_keys_warning(_scene.file(), _spec); !w.empty())
    logger()->warn("{}", w);
  if (options.restart_dir and options.out_dir
      and fs::weakly_canonical(*options.out_dir) != fs::weakly_canonical(*options.restart_dir))
    throw std::runtime_error("--restart " + options.restart_dir->string()
                             + " continues the run in that folder: leave out --out ("
                             + options.out_dir->string() + ")");
  _dir = options.restart_dir ? *options.restart_dir
         : options.out_dir   ? *options.out_dir
                             : fs::path("results") / _name;
  if (options.restart_dir)
    _restart = read_restart(comm, _dir, _scene, _spec.output.xdmf);
}

void RunCommand::announce() const
{
  auto log = logger();
  log->info("liquepipe run: scene '{}' from {}", _name, _options.scene_file.string());
  log->info("{}", _spec.flow.describe());
  log->info("{}", _spec.pipe.describe());
  log->info("{}", _spec.rheology.describe());
  log->info("{}", _spec.interaction.describe());
}

void RunCommand::set_up()
{
  auto log = logger();
  const auto t0 = Clock::now();
  try
  {
    _sim = std::make_unique<PipeSoilInteraction>(_comm, _spec);
  }
  catch (const ConsolidationError& e)
  {
    // (the re-consolidation up to consolidation.start_time: before any result)
    throw std::runtime_error(_options.scene_file.string() + ": " + e.what());
  }
  _unknowns = _sim->flow().num_dofs();
  log->info("{}", _sim->soil().describe());
  log->info("{} mesh: D = {} m, pipe centre at {:.4f} m, {} unknowns (P2/P1) on {} MPI "
            "rank(s); set up in {:.2f} s",
            _spec.tank.half ? "half-tank" : "tank", _spec.tank.pipe_diameter,
            _sim->pipe_centre()[1], _unknowns, _ranks, seconds_since(t0));
  const auto w_eq = _sim->no_soil_equilibrium();
  if (_sim->pipe().motion().any_free())
    log->info("net upward force without soil strength: buoyancy {:.2f} - weight {:.2f} = "
              "{:.2f} N/m; K = {:.1f} N/m2 -> no-soil equilibrium w = {:.2f} mm",
              _sim->buoyancy()[1], -_spec.pipe.weight()[1],
              _sim->buoyancy()[1] + _spec.pipe.weight()[1],
              _spec.pipe.structural_stiffness(), 1e3 * w_eq[1]);
  const auto e = _sim->drag_direction();
  if (dragging())
    log->info("drag force F_drag = -(F_fluid - buoyancy) . ({:.3g}, {:.3g}) per unit length "
              "[N/m]; pipe element size {:.3g} mm",
              e[0], e[1], 1e3 * _sim->pipe_element_size());
  if (_restart)
  {
    _sim->load_state(_restart->state);
    _c.load(_restart->state);
    const auto& l = _restart->state.array("loop.last", 6);
    _last.t = l[0];
    _last.w = {l[1], l[2]};
    _last.v = {l[3], l[4]};
    _last.F_drag = l[5];
    log->info("restart: continuing from t = {:.6g} s (step {}, mesh {} generated at x = "
              "{:.4f} m) of the run in {}",
              _sim->time(), _sim->steps(), _sim->meshes(), _sim->pipe_centre()[0], _dir.string());
  }
}

void RunCommand::open_results()
{
  _results = std::make_unique<io::ResultsDirectory>(_comm, _dir);
  io::write_text(_comm, _results->staged("scene.toml"), _scene.resolved_text());
  _table = std::make_unique<io::CsvTable>(_comm, _results->staged("pipe.csv"),
                                          pipe_table_columns());
  if (_restart)
  {
    for (auto& row : _restart->pipe_rows)
      _table->write_line(row);
    // The earlier fields stay where they are, under a new name: a link (no
    // copy) in the staging folder, so the earlier file is never touched.
    if (_restart->fields and _rank == 0)
    {
      std::error_code ec;
      fs::create_hard_link(_dir / "fields.h5", _results->staged(_restart->fields->h5_to), ec);
      if (ec)
        fs::copy_file(_dir / "fields.h5", _results->staged(_restart->fields->h5_to));
    }
  }
  // The soil model's own tables (a restart keeps their earlier rows, up to
  // its time).
  SoilOutputs soil{_comm, _results.get(), _spec.output.maps};
  if (_restart)
    soil.restart_time = _restart->time;
  _sim->soil().open_outputs(soil);
  if (_spec.output.xdmf)
    _fields = std::make_unique<FieldsFile>(_comm, _results->staged("fields.xdmf"), _c.outputs);
}

/// fields.xdmf at an output time (pipe/FieldsFile).
void RunCommand::write_fields(double t)
{
  if (!_fields)
    return;
  _fields->write(*_sim, t);
  _c.outputs = _fields->meshes();
}

/// The state of every rank, then checkpoint.toml (rank 0), whose time names
/// the state (a restart checks both agree).
void RunCommand::write_checkpoint()
{
  if (!_spec.output.checkpoints or _sim->time() == _checkpoint_time)
    return;
  io::StateArchive a;
  _sim->save_state(a);
  a.put("run.time", _sim->time());
  _c.save(a);
  a.put("loop.last", std::vector<double>{_last.t, _last.w[0], _last.w[1], _last.v[0],
                                         _last.v[1], _last.F_drag});
  a.save(_results->staged(fmt::format("checkpoint.rank{}.bin", _rank)));
  MPI_Barrier(_comm);
  io::write_text(_comm, _results->staged("checkpoint.toml.tmp"),
                 fmt::format("# liquepipe run checkpoint: continue with\n"
                             "#   liquepipe run scene.toml --restart DIR\n"
                             "time = {:.17g}\nsteps = {}\nranks = {}\n",
                             _sim->time(), _c.steps, _ranks));
  if (_rank == 0)
    fs::rename(_results->staged("checkpoint.toml.tmp"), _results->staged("checkpoint.toml"));
  _checkpoint_time = _sim->time();
}

/// A completed step: its row, the drag statistics, the outputs due.
void RunCommand::record(const StepRecord& rec)
{
  _last = rec;
  ++_c.steps;
  _c.rejected += rec.rejected;
  _c.remeshes += rec.remeshed;
  _c.t_flow += rec.wall_time;
  _c.max_speed = std::max(_c.max_speed, std::hypot(rec.v[0], rec.v[1]));
  const auto t0 = Clock::now();
  _table->write(pipe_table_row(*_table, rec));
  if (dragging())
  {
    const auto v = _sim->pipe().motion().prescribed_velocity(rec.t);
    const double full = _sim->pipe().motion().max_prescribed_speed(0, _spec.interaction.end_time);
    if (std::isnan(_c.F_start) and std::hypot(v[0], v[1]) >= full * (1 - 1e-9))
      _c.F_start = rec.F_drag;
    _c.F_max = std::max(_c.F_max, rec.F_drag);
  }
  if (std::isfinite(rec.remesh_jump))
    _c.max_jump = std::isnan(_c.max_jump) ? rec.remesh_jump : std::max(_c.max_jump, rec.remesh_jump);
  if (rec.t >= _c.next_output - 1e-12 or _sim->finished())
  {
    write_fields(rec.t);
    _sim->write_soil_outputs();
    while (_c.next_output <= rec.t + 1e-12)
      _c.next_output += _spec.output.interval;
    _c.t_output += seconds_since(t0);
    write_checkpoint();
  }
  else
    _c.t_output += seconds_since(t0);
  if (rec.remeshed)
    logger()->info("t = {:.4g} s: mesh {} generated around the pipe at x = {:.4f} m ({}){}",
                   rec.t, _sim->meshes(), _sim->pipe_centre()[0], to_string(rec.remesh_reason),
                   std::isfinite(rec.remesh_jump)
                       ? fmt::format("; force jump {:.2e} of the hydrodynamic force",
                                     rec.remesh_jump)
                       : "");
}

void RunCommand::progress(const StepRecord& rec, Clock::time_point t_loop,
                          Clock::time_point& last)
{
  if (!(seconds_since(last) >= _spec.output.progress_interval or _sim->finished()))
    return;
  last = Clock::now();
  const double elapsed = seconds_since(t_loop);
  // Steps grow as the pipe slows down, so a rate-based estimate is
  // pessimistic early on: show it once 5 % of the time is done.
  const double done = rec.t / _spec.interaction.end_time;
  const std::string eta = _sim->finished() ? "0 s"
                          : done < 0.05    ? "?"
                                           : fmt::format("{:.0f} s", elapsed / done * (1 - done));
  const auto e = _sim->drag_direction();
  if (dragging())
    logger()->info("t = {:7.3f} s ({:3.0f} %)  x = {:8.2f} mm  v = {:7.3f} mm/s  F_drag = "
                   "{:9.4g} N/m  step {:.3g} s  {} {:2d}  mesh {}  steps {}  ETA {}",
                   rec.t, 100 * done, 1e3 * (rec.w[0] * e[0] + rec.w[1] * e[1]),
                   1e3 * (rec.v[0] * e[0] + rec.v[1] * e[1]), rec.F_drag, rec.dt,
                   iteration_kind(), rec.newton_iterations, rec.mesh, _c.steps, eta);
  else
    logger()->info("t = {:7.3f} s ({:3.0f} %)  w = {:8.3f} mm  v = {:9.3e} m/s  step {:.3g} s  "
                   "{} {:2d}  steps {}  ETA {}{}",
                   rec.t, 100 * done, 1e3 * rec.w[1], rec.v[1], rec.dt, iteration_kind(),
                   rec.newton_iterations, _c.steps, eta, rec.arrested ? "  (arrested)" : "");
}

/// The time loop. SIGINT/SIGTERM stop it after the step in progress; a
/// failed step ends it; either way the steps done are kept.
void RunCommand::loop()
{
  auto last = Clock::now();
  const auto t_loop = Clock::now();
  if (!_restart)
    _sim->write_soil_outputs(); // the liquefied start
  try
  {
    while (!_sim->finished())
    {
      if ((_interrupted = io::stop_requested(_comm)))
        break;
      // Into a fresh record first: `_last` must keep the last completed
      // step if this one throws.
      const StepRecord rec = _sim->step();
      record(rec);
      progress(rec, t_loop, last);
      io::work_unit_done(); // --stop-after-steps
    }
  }
  catch (const StepFailure& e)
  {
    _failure = e.what();
    _code = dynamic_cast<const CouplingDivergence*>(&e) ? 3 : 2;
  }
  catch (const std::exception& e)
  {
    // E.g. a regenerated mesh that gmsh cannot build (the pipe reached the
    // surface): still a failed run whose steps so far are kept.
    _failure = e.what();
    _code = 2;
  }
  if (!_interrupted and _failure.empty())
    _interrupted = io::stop_requested(_comm);
  if (_interrupted)
    write_checkpoint();
  if (_fields)
  {
    _fields->close();
    io::merge_xdmf_time_series(_comm, _results->staged("fields.xdmf"),
                               _restart and _restart->fields ? &*_restart->fields : nullptr);
  }
}

/// The scene rerun to its end (a --verify run): the result's value.
double RunCommand::rerun(const io::RunSpec& s, const std::string& label,
                         std::int64_t& unknowns) const
{
  const auto t0 = Clock::now();
  PipeSoilInteraction v(_comm, s);
  unknowns = v.flow().num_dofs();
  StepRecord last;
  while (!v.finished())
    last = v.step();
  const double q = dragging() ? last.F_drag : v.pipe().displacement()[1];
  logger()->info("verify: {}: {} unknowns, {} = {:.6g} ({:.1f} s)", label, unknowns,
                 dragging() ? "final drag force [N/m]" : "final displacement w [m]", q,
                 seconds_since(t0));
  return q;
}

/// --verify: the same scene on a finer mesh (pipe edges x sqrt 2, far size
/// / sqrt 2) and with a 3x sharper regularisation; estimate_error() with an
/// assumed first-order rate in the unknowns (two meshes show no rate). A
/// failed rerun is reported, never costs the results of the run itself.
void RunCommand::verify()
{
  if (!(_options.verify and _failure.empty() and !_interrupted))
    return;
  const auto t0 = Clock::now();
  const double Q = dragging() ? _last.F_drag : _sim->pipe().displacement()[1];
  try
  {
    io::RunSpec finer = _spec, sharper = _spec;
    finer.tank.pipe_segments
        = std::max(8, 4 * int(std::lround(_spec.tank.pipe_segments * std::sqrt(2.0) / 4)));
    finer.tank.far_size /= std::sqrt(2.0);
    const RegularizedNewtonParameters& newton = _spec.flow.newton;
    const bool pap = newton.regularization == Regularization::papanastasiou;
    sharper.flow.newton.regularization_parameter = pap ? verify_sharpening * newton.regularization_parameter
                                                       : newton.regularization_parameter / verify_sharpening;
    std::int64_t n_finer = 0, n_sharper = 0;
    const double Q_finer
        = rerun(finer, fmt::format("mesh with {} pipe edges", finer.tank.pipe_segments), n_finer);
    // The exact-yield methods have no regularisation to sharpen: their
    // error is the mesh's alone (the rerun would repeat this run).
    const bool exact = _sim->flow().exact_yield();
    const double Q_sharper
        = exact ? Q
                : rerun(sharper,
                        fmt::format("regularisation {:.4g}", sharper.flow.newton.regularization_parameter),
                        n_sharper);
    const ErrorEstimate e = estimate_error({Q, double(_unknowns)}, {Q_finer, double(n_finer)},
                                           std::nullopt, 1.0, Q_sharper, verify_sharpening);
    const double rel = std::abs(e.error) / std::max(std::abs(Q), 1e-300);
    const bool ok = rel <= _options.verify_tolerance;
    io::CsvTable t(_comm, _results->staged("verify.csv"),
                   {"value", "unknowns", "value_finer", "unknowns_finer", "value_sharper",
                    "regularization_sharper", "mesh_error", "regularization_error",
                    "error_estimate", "relative_error_estimate", "tolerance", "within_tolerance",
                    "wall_time"});
    t.write(t.row().set("value", Q).set("unknowns", double(_unknowns)).set("value_finer", Q_finer)
                .set("unknowns_finer", double(n_finer)).set("value_sharper", Q_sharper)
                .set("regularization_sharper",
                     exact ? std::numeric_limits<double>::quiet_NaN()
                           : sharper.flow.newton.regularization_parameter)
                .set("mesh_error", e.mesh_error).set("regularization_error", e.regularization_error)
                .set("error_estimate", e.error).set("relative_error_estimate", rel)
                .set("tolerance", _options.verify_tolerance).set("within_tolerance", ok)
                .set("wall_time", seconds_since(t0)));
    logger()->info("verify: {} = {:.6g}, estimated error {:+.3g} ({:.2g} %: mesh {:+.3g}, "
                   "regularisation {:+.3g}{})",
                   dragging() ? "final drag force [N/m]" : "final displacement w [m]", Q, e.error,
                   100 * rel, e.mesh_error, e.regularization_error,
                   exact ? ": none, exact yield" : "");
    if (!ok)
      logger()->warn("verify: the estimated error {:.2g} % exceeds the tolerance {:.2g} %: "
                     "refine the mesh (domain.pipe_segments, domain.far_size){}",
                     100 * rel, 100 * _options.verify_tolerance,
                     exact ? "" : " or sharpen the regularisation");
  }
  catch (const std::exception& e)
  {
    logger()->warn("verify: a rerun failed ({}); the run's own results are kept", e.what());
  }
}

void RunCommand::write_summary()
{
  const PipeSoilInteraction& sim = *_sim;
  const LoopTimings& tm = sim.timings();
  io::Summary s;
  s.set("scene", _name);
  s.set("status", !_failure.empty() ? "failed" : _interrupted ? "interrupted" : "completed");
  if (_interrupted)
    s.set("interrupted_by", io::signal_name(_interrupted));
  if (_restart)
    s.set("restarted_from", _restart->time);
  if (!_failure.empty())
    s.set("failure", _failure);
  s.set("end_time", sim.time()).set("final_displacement", sim.pipe().displacement()[1]);
  s.set("final_velocity", sim.pipe().velocity()[1]).set("max_speed", _c.max_speed);
  s.set("no_soil_equilibrium", sim.no_soil_equilibrium()[1]);
  s.set("arrest_time", sim.arrest_time()).set("arrest_speed", _spec.interaction.arrest_speed);
  s.set("arrest_criterion", _sim->flow().exact_yield()
                                ? "held rigidly: no yielded strain point in the cells touching "
                                  "the pipe, |v| within the solver tolerance"
                                : "|v| < arrest_speed (regularised: the pipe creeps)");
  s.set("arrest_time_lower", sim.arrest_time_lower()).set("steps", _c.steps);
  s.set("rejected_steps", _c.rejected).set("newton_iterations", sim.total_newton_iterations());
  s.set("meshes", sim.meshes()).set("consolidation_steps", sim.soil().steps());
  s.set("unknowns", _unknowns).set("wall_time", seconds_since(_start));
  s.set("wall_time_steps", _c.t_flow).set("wall_time_output", _c.t_output);
  s.set("wall_time_flow", tm.flow).set("wall_time_remesh", tm.remesh);
  s.set("wall_time_transfer", tm.transfer).set("wall_time_remesh_jump", tm.jump);
  s.set("wall_time_consolidation", tm.consolidation).set("wall_time_rheology", tm.rheology);
  s.set("wall_time_mesh_motion", tm.motion);
  s.set("consolidation_model", sim.soil().name());
  sim.soil().summarise(s, tm);
  s.set("frame", _spec.interaction.mesh_policy.frame == MeshFrame::ale ? "ale" : "fixed_mesh");
  s.set("max_remesh_jump", _c.max_jump).set("final_displacement_x", sim.pipe().displacement()[0]);
  s.set("final_velocity_x", sim.pipe().velocity()[0]);
  s.set("transfer_failures", sim.transfer_failures());
  if (dragging())
  {
    const auto e = sim.drag_direction();
    s.set("drag_direction", std::vector<double>{e[0], e[1]});
    s.set("drag_force_at_full_speed", _c.F_start).set("drag_force_final", _last.F_drag);
    s.set("drag_force_max", _c.F_max);
    s.set("travel", sim.pipe().displacement()[0] * e[0] + sim.pipe().displacement()[1] * e[1]);
  }
  s.write(_comm, _results->staged("summary.toml"), {"liquepipe run summary (SI units)"});
  if (sim.transfer_failures() > 0)
    logger()->warn("{} regeneration(s) could not carry the flow over and started Newton from rest",
                   sim.transfer_failures());
  // Results already written are kept, also when the run failed.
  _table.reset();
  _sim->soil().close_outputs();
  _results->commit();
}

int RunCommand::report()
{
  auto log = logger();
  const double wall = seconds_since(_start);
  if (_interrupted)
  {
    log->warn("interrupted by {} at t = {:.6g} s: the {} step(s) done are in {} "
              "(summary.toml: status = \"interrupted\"); continue with: liquepipe run {} "
              "--restart {}",
              io::signal_name(_interrupted), _sim->time(), _c.steps, _dir.string(),
              _options.scene_file.string(), _dir.string());
    _code = 128 + _interrupted;
  }
  else if (!_failure.empty())
  {
    log->error("run stopped at t = {:.6g} s: {}", _sim->time(), _failure);
    log->error("the {} step(s) done are in {}/pipe.csv (summary.toml: status = \"failed\")",
               _c.steps, _dir.string());
  }
  else if (dragging())
  {
    const auto e = _sim->drag_direction();
    log->info("drag force {:.4g} N/m at full speed, {:.4g} N/m at the end (max {:.4g}); travel "
              "{:.1f} mm; {} steps ({} rejected), {} {} iterations, {} mesh(es){}; wall {:.2f} "
              "s (steps {:.2f} s, output {:.2f} s)",
              _c.F_start, _last.F_drag, _c.F_max, 1e3 * (_last.w[0] * e[0] + _last.w[1] * e[1]),
              _c.steps, _c.rejected, _sim->total_newton_iterations(), iteration_kind(),
              _sim->meshes(),
              _c.remeshes > 0 ? fmt::format(", largest force jump at a remesh {:.2e}", _c.max_jump)
                              : "",
              wall, _c.t_flow, _c.t_output);
  }
  else
  {
    if (_sim->arrest_time() >= 0 and _sim->flow().exact_yield())
      log->info("pipe held rigidly by unyielded soil from t = {:.3f} s (it stopped after t = "
                "{:.3f} s; exact yield)",
                _sim->arrest_time(), _sim->arrest_time_lower());
    else if (_sim->arrest_time() >= 0)
      log->info("pipe arrested (|v| < {:.1e} m/s) from t = {:.3f} s",
                _spec.interaction.arrest_speed, _sim->arrest_time());
    else
      log->info("pipe still moving at t = {:.3f} s (v = {:.3e} m/s)", _last.t, _last.v[1]);
    log->info("final displacement {:.3f} mm (no-soil equilibrium {:.3f} mm); {} steps ({} "
              "rejected), {} {} iterations, {} mesh(es); wall {:.2f} s (steps {:.2f} s, output "
              "{:.2f} s)",
              1e3 * _last.w[1], 1e3 * _sim->no_soil_equilibrium()[1], _c.steps, _c.rejected,
              _sim->total_newton_iterations(), iteration_kind(), _sim->meshes(), wall,
              _c.t_flow, _c.t_output);
  }
  if (_spec.output.plots and _options.plots)
    io::run_plot(_comm, dragging() ? "dragging" : "flotation", _dir,
                        _options.quiet());
  return _code;
}
} // namespace

int run(MPI_Comm comm, const CommonOptions& options)
{
  if (io::is_box_scene(options.scene_file))
    return run_box(comm, options);
  // SIGINT/SIGTERM from here on stop the run after the step in progress
  // (meshing included), with the steps done committed; a second one ends it.
  io::catch_interrupts();
  RunCommand command(comm, options);
  command.announce();
  command.set_up();
  command.open_results();
  command.loop();
  command.verify();
  command.write_summary();
  return command.report();
}

} // namespace liquepipe::app
