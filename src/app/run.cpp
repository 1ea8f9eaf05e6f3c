#include "commands.h"

#include "../io/Results.h"
#include "../io/XdmfTimeSeries.h"
#include "../io/RunScene.h"
#include "../io/Scene.h"
#include "../pipe/PipeSoilInteraction.h"

#include "../io/StateArchive.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/io/XDMFFile.h>
#include <dolfinx/mesh/Mesh.h>

namespace liquepipe::app
{

namespace
{
namespace fs = std::filesystem;

/// What `run --restart DIR` continues from: the checkpoint of the run in DIR.
struct RestartPoint
{
  io::StateArchive state;
  double time = 0;
  int steps = 0;
  std::vector<std::string> pipe_rows; ///< rank 0: pipe.csv rows up to `time`
  std::optional<io::XdmfEarlierSteps> fields;
};

/// The resolved scene without comments and end times (a restart may run on
/// to a later end time; everything else must be the run's own).
std::vector<std::string> comparable_lines(const std::string& text)
{
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty() and line[0] != '#' and line.rfind("end_time", 0) != 0)
      lines.push_back(line);
  return lines;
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

RestartPoint read_restart(MPI_Comm comm, const fs::path& dir, const io::Scene& scene,
                          const std::string& pipe_header, bool xdmf)
{
  int rank, ranks;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  const fs::path meta = dir / "checkpoint.toml";
  if (!fs::exists(meta))
    throw std::runtime_error(
        "--restart " + dir.string() + ": no checkpoint there (" + meta.string()
        + " is missing). A run writes one at every output time and when it is "
          "interrupted (SIGINT/SIGTERM), unless output.checkpoints = false; a "
          "killed run (SIGKILL) leaves its partial results in "
        + (dir / ".incomplete").string() + " without one");
  RestartPoint r;
  toml::table t;
  try
  {
    t = toml::parse_file(meta.string());
  }
  catch (const toml::parse_error& e)
  {
    throw std::runtime_error(meta.string() + " is not valid TOML: "
                             + std::string(e.description()));
  }
  r.time = t["time"].value_or(-1.0);
  r.steps = t["steps"].value_or(-1);
  const int written_ranks = t["ranks"].value_or(0);
  if (written_ranks != ranks)
    throw std::runtime_error(fmt::format(
        "--restart {}: the checkpoint was written by {} MPI rank(s), this run has {}: "
        "restart with mpirun -np {} (the mesh partition must be the same)",
        dir.string(), written_ranks, ranks, written_ranks));
  const auto old_scene = comparable_lines(read_file(dir / "scene.toml"));
  const auto new_scene = comparable_lines(scene.resolved_text());
  if (old_scene != new_scene)
  {
    std::size_t k = 0;
    while (k < old_scene.size() and k < new_scene.size() and old_scene[k] == new_scene[k])
      ++k;
    throw std::runtime_error(fmt::format(
        "--restart {}: {} is not the scene of that run (first difference: '{}' in the "
        "run, '{}' here); only time.end_time may change. Restart with {}",
        dir.string(), scene.file(), k < old_scene.size() ? old_scene[k] : "",
        k < new_scene.size() ? new_scene[k] : "", (dir / "scene.toml").string()));
  }
  r.state = io::StateArchive::load(dir / fmt::format("checkpoint.rank{}.bin", rank));
  if (r.state.scalar("run.time") != r.time)
    throw std::runtime_error("--restart " + dir.string() + ": " + meta.string()
                             + " and the checkpoint files are of different times "
                               "(a run killed while writing them?)");
  // pipe.csv on rank 0; a problem is reported on every rank (all must stop).
  std::string problem;
  if (rank == 0)
  {
    std::ifstream in(dir / "pipe.csv");
    std::string line;
    if (!in or !std::getline(in, line) or line != pipe_header)
      problem = "--restart " + dir.string() + ": pipe.csv is missing or has other columns";
    // (Its times have 12 significant digits.)
    while (problem.empty() and std::getline(in, line))
    {
      const double t_row = std::strtod(line.c_str(), nullptr);
      if (t_row > r.time * (1 + 1e-10))
        break;
      r.pipe_rows.push_back(line);
    }
    if (problem.empty() and int(r.pipe_rows.size()) != r.steps)
      problem = fmt::format(
          "--restart {}: pipe.csv has {} steps up to t = {:.9g} s, the checkpoint {}",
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
} // namespace

int run(MPI_Comm comm, const CommonOptions& options)
{
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  auto log = io::logger();
  auto seconds_since = [](clock::time_point t)
  { return std::chrono::duration<double>(clock::now() - t).count(); };

  // SIGINT/SIGTERM from here on stop the run after the step in progress
  // (meshing included), with the steps done committed; a second one ends it.
  io::catch_interrupts();
  // Read and validate everything before meshing or touching the results.
  io::Scene scene = io::Scene::from_file(options.scene_file);
  const std::string name = io::read_scene_name(scene);
  io::RunSpec spec = io::read_run(scene);
  scene.check_no_unknown_keys();
  if (options.restart_dir and options.out_dir
      and fs::weakly_canonical(*options.out_dir) != fs::weakly_canonical(*options.restart_dir))
    throw std::runtime_error("--restart " + options.restart_dir->string()
                             + " continues the run in that folder: leave out --out ("
                             + options.out_dir->string() + ")");
  const std::filesystem::path dir
      = options.restart_dir ? *options.restart_dir
        : options.out_dir   ? *options.out_dir
                            : std::filesystem::path("results") / name;
  const std::vector<std::string> pipe_columns
      = {"t", "w_x", "w_y", "v_x", "v_y", "F_fluid_x", "F_fluid_y", "F_struct_x",
         "F_struct_y", "p_eff_pipe", "tau_y_pipe", "eta_pipe", "newton_iterations",
         "dt", "coupling_iterations", "rejected", "remeshed", "mesh_quality",
         "error_estimate", "arrested", "wall_time", "F_drag", "remesh_reason",
         "remesh_jump", "u_e_pipe_top", "mesh", "travel"};
  std::optional<RestartPoint> restart;
  if (options.restart_dir)
  {
    std::string header;
    for (auto& c : pipe_columns)
      header += (header.empty() ? "" : ",") + c;
    restart = read_restart(comm, dir, scene, header, spec.output.xdmf);
  }
  int rank;
  MPI_Comm_rank(comm, &rank);

  log->info("liquepipe run: scene '{}' from {}", name, options.scene_file.string());
  log->info("{}", spec.flow.describe());
  // Progress lines count the flow method's iterations.
  const std::string iteration_kind
      = spec.flow.method == FlowMethod::augmented_lagrangian ? "ALG2" : "Newton";
  log->info("{}", spec.pipe.describe());
  log->info("{}", spec.rheology.describe());
  if (spec.consolidation)
    log->info("{}", spec.consolidation->describe());
  log->info("{}", spec.interaction.describe());

  const auto t_setup = clock::now();
  PipeSoilInteraction sim(comm, spec.tank, spec.flow, spec.rheology, spec.pipe,
                          spec.consolidation, spec.motion, spec.interaction);
  const auto w_eq = sim.no_soil_equilibrium();
  const double K = spec.pipe.structural_stiffness();
  int ranks;
  MPI_Comm_size(comm, &ranks);
  log->info("{} mesh: D = {} m, pipe centre at {:.4f} m, {} unknowns (P2/P1) on "
            "{} MPI rank(s); set up in {:.2f} s",
            spec.tank.half ? "half-tank" : "tank", spec.tank.pipe_diameter,
            sim.pipe_centre()[1], sim.flow().num_dofs(), ranks,
            seconds_since(t_setup));
  const PipeMotionParameters& motion = sim.pipe().motion();
  // Dragging-style output (force along the motion) when the motion is
  // prescribed; flotation-style (vertical displacement) otherwise.
  const bool dragging = motion.prescribed_motion();
  const auto e = sim.drag_direction();
  if (motion.any_free())
    log->info("net upward force without soil strength: buoyancy {:.2f} - weight "
              "{:.2f} = {:.2f} N/m; K = {:.1f} N/m2 -> no-soil equilibrium "
              "w = {:.2f} mm",
              sim.buoyancy()[1], -spec.pipe.weight()[1],
              sim.buoyancy()[1] + spec.pipe.weight()[1], K, 1e3 * w_eq[1]);
  if (dragging)
    log->info("drag force F_drag = -(F_fluid - buoyancy) . ({:.3g}, {:.3g}) per "
              "unit length [N/m]; pipe element size {:.3g} mm",
              e[0], e[1], 1e3 * sim.pipe_element_size());

  const std::int64_t unknowns = sim.flow().num_dofs();
  if (restart)
  {
    sim.load_state(restart->state);
    log->info("restart: continuing from t = {:.6g} s (step {}, mesh {} generated at "
              "x = {:.4f} m) of the run in {}",
              sim.time(), sim.steps(), sim.meshes(), sim.pipe_centre()[0], dir.string());
  }
  io::ResultsDirectory results(comm, dir);
  io::write_text(comm, results.staged("scene.toml"), scene.resolved_text());
  io::CsvWriter table(comm, results.staged("pipe.csv"), pipe_columns);
  if (restart)
  {
    for (auto& row : restart->pipe_rows)
      table.raw_line(row);
    // The earlier fields stay where they are, under a new name: a link (no
    // copy) in the staging folder, so the earlier file is never touched.
    if (restart->fields and rank == 0)
    {
      std::error_code ec;
      fs::create_hard_link(dir / "fields.h5", results.staged(restart->fields->h5_to), ec);
      if (ec)
        fs::copy_file(dir / "fields.h5", results.staged(restart->fields->h5_to));
    }
  }
  std::unique_ptr<dolfinx::io::XDMFFile> file;
  if (spec.output.xdmf)
    file = std::make_unique<dolfinx::io::XDMFFile>(
        comm, results.staged("fields.xdmf"), "w");
  int outputs = 0;
  double next_output = 0;
  std::string mesh_name;
  auto write_fields = [&](double t)
  {
    if (!file)
      return;
    // A moving (or regenerated) mesh: a new mesh grid per output time, each
    // function attached to it (see ../shared notes; ParaView plays it with
    // the right geometry at every time). A mesh that has not changed since
    // the last output (fixed mesh) is written once.
    sim.prepare_output();
    auto mesh = sim.flow().mesh();
    if (sim.mesh_changed() or mesh_name.empty())
    {
      mesh_name = "mesh_" + std::to_string(outputs++);
      mesh->name = mesh_name;
      file->write_mesh(*mesh);
    }
    const std::string xpath = "/Xdmf/Domain/Grid[@Name='" + mesh_name + "']";
    const auto fields = sim.flow().output_fields();
    for (auto& f : fields)
      file->write_function(*f, t, xpath);
    dolfinx::fem::Function<double> p(fields[1]->function_space()); // P2, as the geometry
    p.interpolate(*sim.p_eff_field());
    p.name = "p_eff";
    file->write_function(p, t, xpath);
  };

  double t_flow = 0, t_output = 0;
  double max_speed = 0;
  int steps = 0, rejected = 0, remeshes = 0;
  // Drag force statistics of a prescribed motion: at the first step at full
  // speed, at the end, the largest; the largest force jump at a remesh.
  const double full_speed = motion.max_prescribed_speed(0, spec.interaction.end_time);
  // (NaN when nothing was measured.)
  double F_start = std::nan(""), F_max = 0, max_jump = std::nan("");
  StepRecord rec;
  if (restart)
  {
    const auto& c = restart->state.array("loop.counters", 11);
    steps = int(c[0]);
    rejected = int(c[1]);
    remeshes = int(c[2]);
    t_flow = c[3];
    t_output = c[4];
    max_speed = c[5];
    F_start = c[6];
    F_max = c[7];
    max_jump = c[8];
    next_output = c[9];
    outputs = int(c[10]);
    const auto& l = restart->state.array("loop.last", 6);
    rec.t = l[0];
    rec.w = {l[1], l[2]};
    rec.v = {l[3], l[4]};
    rec.F_drag = l[5];
  }
  // A checkpoint: the state of every rank, then checkpoint.toml (rank 0),
  // whose time names the state (a restart checks both agree).
  double checkpoint_time = -1;
  auto write_checkpoint = [&]()
  {
    if (!spec.output.checkpoints or sim.time() == checkpoint_time)
      return;
    io::StateArchive a;
    sim.save_state(a);
    a.put("run.time", sim.time());
    a.put("loop.counters",
          std::vector<double>{double(steps), double(rejected), double(remeshes), t_flow,
                              t_output, max_speed, F_start, F_max, max_jump,
                              next_output, double(outputs)});
    a.put("loop.last", std::vector<double>{rec.t, rec.w[0], rec.w[1], rec.v[0],
                                           rec.v[1], rec.F_drag});
    a.save(results.staged(fmt::format("checkpoint.rank{}.bin", rank)));
    MPI_Barrier(comm);
    io::write_text(comm, results.staged("checkpoint.toml.tmp"),
                   fmt::format("# liquepipe run checkpoint: continue with\n"
                               "#   liquepipe run scene.toml --restart DIR\n"
                               "time = {:.17g}\nsteps = {}\nranks = {}\n",
                               sim.time(), steps, ranks));
    if (rank == 0)
      fs::rename(results.staged("checkpoint.toml.tmp"), results.staged("checkpoint.toml"));
    checkpoint_time = sim.time();
  };
  int interrupted = 0;
  auto last_progress = clock::now();
  const auto t_loop = clock::now();
  std::string failure;
  int code = 0;
  try
  {
    while (!sim.finished())
    {
      if ((interrupted = io::stop_requested(comm)))
        break;
      // Into a fresh record first: `rec` must keep the last completed step
      // if this one throws (GCC may build a returned aggregate in place).
      const StepRecord completed = sim.step();
      rec = completed;
      ++steps;
      rejected += rec.rejected;
      remeshes += rec.remeshed;
      t_flow += rec.wall_time;
      max_speed = std::max(max_speed, std::hypot(rec.v[0], rec.v[1]));
      const auto t_out0 = clock::now();
      table.row({rec.t, rec.w[0], rec.w[1], rec.v[0], rec.v[1], rec.F_fluid[0],
                 rec.F_fluid[1], rec.F_struct[0], rec.F_struct[1], rec.p_eff_pipe,
                 rec.tau_y_pipe, rec.eta_pipe, double(rec.newton_iterations), rec.dt,
                 double(rec.coupling_iterations), double(rec.rejected),
                 double(rec.remeshed), rec.mesh_quality, rec.error_estimate,
                 double(rec.arrested), rec.wall_time, rec.F_drag,
                 double(int(rec.remesh_reason)), rec.remesh_jump, rec.u_e_pipe_top,
                 double(rec.mesh), rec.travel});
      if (dragging)
      {
        const auto v = motion.prescribed_velocity(rec.t);
        if (std::isnan(F_start) and std::hypot(v[0], v[1]) >= full_speed * (1 - 1e-9))
          F_start = rec.F_drag;
        F_max = std::max(F_max, rec.F_drag);
      }
      if (std::isfinite(rec.remesh_jump))
        max_jump = std::isnan(max_jump) ? rec.remesh_jump
                                        : std::max(max_jump, rec.remesh_jump);
      if (rec.t >= next_output - 1e-12 or sim.finished())
      {
        write_fields(rec.t);
        while (next_output <= rec.t + 1e-12)
          next_output += spec.output.interval;
        t_output += seconds_since(t_out0);
        write_checkpoint();
      }
      else
        t_output += seconds_since(t_out0);
      if (rec.remeshed)
        log->info("t = {:.4g} s: mesh {} generated around the pipe at x = {:.4f} m "
                  "({}){}",
                  rec.t, sim.meshes(), sim.pipe_centre()[0],
                  to_string(rec.remesh_reason),
                  std::isfinite(rec.remesh_jump)
                      ? fmt::format("; force jump {:.2e} of the hydrodynamic force",
                                    rec.remesh_jump)
                      : "");
      if (seconds_since(last_progress) >= spec.output.progress_interval
          or sim.finished())
      {
        last_progress = clock::now();
        const double elapsed = seconds_since(t_loop);
        // Steps grow as the pipe slows down, so a rate-based estimate is
        // pessimistic early on: show it once 5 % of the time is done.
        const double done = rec.t / spec.interaction.end_time;
        const std::string eta
            = sim.finished() ? "0 s"
              : done < 0.05  ? "?"
                             : fmt::format("{:.0f} s", elapsed / done * (1 - done));
        if (dragging)
          log->info("t = {:7.3f} s ({:3.0f} %)  x = {:8.2f} mm  v = {:7.3f} mm/s  "
                    "F_drag = {:9.4g} N/m  step {:.3g} s  {} {:2d}  mesh {}  "
                    "steps {}  ETA {}",
                    rec.t, 100 * done, 1e3 * (rec.w[0] * e[0] + rec.w[1] * e[1]),
                    1e3 * (rec.v[0] * e[0] + rec.v[1] * e[1]), rec.F_drag, rec.dt,
                    iteration_kind, rec.newton_iterations, rec.mesh, steps, eta);
        else
          log->info("t = {:7.3f} s ({:3.0f} %)  w = {:8.3f} mm  v = {:9.3e} m/s  "
                    "step {:.3g} s  {} {:2d}  steps {}  ETA {}{}",
                    rec.t, 100 * done, 1e3 * rec.w[1], rec.v[1], rec.dt,
                    iteration_kind, rec.newton_iterations, steps, eta,
                    rec.arrested ? "  (arrested)" : "");
      }
      io::work_unit_done(); // --stop-after-steps
    }
  }
  catch (const StepFailure& e)
  {
    failure = e.what();
    code = dynamic_cast<const CouplingDivergence*>(&e) ? 3 : 2;
  }
  catch (const std::exception& e)
  {
    // E.g. a regenerated mesh that gmsh cannot build (the pipe reached the
    // surface): still a failed run whose steps so far are kept.
    failure = e.what();
    code = 2;
  }
  if (!interrupted and failure.empty())
    interrupted = io::stop_requested(comm);
  if (interrupted)
    write_checkpoint();
  if (file)
  {
    file->close();
    io::merge_xdmf_time_series(comm, results.staged("fields.xdmf"),
                               restart and restart->fields ? &*restart->fields : nullptr);
  }

  // --verify: the same scene on a finer mesh and with a sharper
  // regularisation; the estimated error of the result (w at the end, or the
  // final drag force) goes to verify.csv and the log. A failed rerun is
  // reported, never costs the results of the run itself.
  if (options.verify and failure.empty() and !interrupted)
  {
    const auto t_verify = clock::now();
    const double Q = dragging ? rec.F_drag : sim.pipe().displacement()[1];
    const char* what = dragging ? "final drag force [N/m]" : "final displacement w [m]";
    auto rerun = [&](io::RunSpec s, const std::string& label, std::int64_t& n)
    {
      const auto t0 = clock::now();
      PipeSoilInteraction v(comm, s.tank, s.flow, s.rheology, s.pipe, s.consolidation,
                            s.motion, s.interaction);
      n = v.flow().num_dofs();
      StepRecord last;
      while (!v.finished())
        last = v.step();
      const double q = dragging ? last.F_drag : v.pipe().displacement()[1];
      log->info("verify: {}: {} unknowns, {} = {:.6g} ({:.1f} s)", label, n, what, q,
                seconds_since(t0));
      return q;
    };
    try
    {
      io::RunSpec finer = spec;
      finer.tank.pipe_segments
          = std::max(8, 4 * int(std::lround(spec.tank.pipe_segments * std::sqrt(2.0) / 4)));
      finer.tank.far_size /= std::sqrt(2.0);
      io::RunSpec sharper = spec;
      const bool pap = spec.flow.regularization == Regularization::papanastasiou;
      sharper.flow.regularization_parameter
          = pap ? 3 * spec.flow.regularization_parameter
                : spec.flow.regularization_parameter / 3;
      std::int64_t n_finer = 0, n_sharper = 0;
      const double Q_finer = rerun(finer, fmt::format("mesh with {} pipe edges",
                                                      finer.tank.pipe_segments),
                                   n_finer);
      const double Q_sharper = rerun(sharper, fmt::format("regularisation {:.4g}",
                                                          sharper.flow.regularization_parameter),
                                     n_sharper);
      // Two meshes only: an assumed first-order rate in the unknowns (the
      // refined mesh has about twice as many), error = 2 (Q - Q_finer);
      // regularisation error ~ 1/m: (Q - Q_sharper)/(1 - 1/3).
      const double ratio = double(n_finer) / double(unknowns);
      const double mesh_error = (Q - Q_finer) / (1 - 1 / ratio);
      const double regularization_error = (Q - Q_sharper) / (1 - 1.0 / 3);
      const double error = mesh_error + regularization_error;
      const double rel = std::abs(error) / std::max(std::abs(Q), 1e-300);
      const bool ok = rel <= options.verify_tolerance;
      io::CsvWriter table(comm, results.staged("verify.csv"),
                          {"value", "unknowns", "value_finer", "unknowns_finer",
                           "value_sharper", "regularization_sharper", "mesh_error",
                           "regularization_error", "error_estimate",
                           "relative_error_estimate", "tolerance", "within_tolerance",
                           "wall_time"});
      table.row({Q, double(unknowns), Q_finer, double(n_finer), Q_sharper,
                 sharper.flow.regularization_parameter, mesh_error,
                 regularization_error, error, rel, options.verify_tolerance,
                 double(ok), seconds_since(t_verify)});
      log->info("verify: {} = {:.6g}, estimated error {:+.3g} ({:.2g} %: mesh {:+.3g}, "
                "regularisation {:+.3g})",
                what, Q, error, 100 * rel, mesh_error, regularization_error);
      if (!ok)
        log->warn("verify: the estimated error {:.2g} % exceeds the tolerance {:.2g} %: "
                  "refine the mesh (domain.pipe_segments, domain.far_size) or sharpen "
                  "the regularisation",
                  100 * rel, 100 * options.verify_tolerance);
    }
    catch (const std::exception& e)
    {
      log->warn("verify: a rerun failed ({}); the run's own results are kept", e.what());
    }
  }

  const double wall = seconds_since(t_start);
  std::ostringstream summary;
  summary << "# liquepipe run summary (SI units)\n"
          << "scene = \"" << name << "\"\n"
          << "status = \""
          << (!failure.empty() ? "failed" : interrupted ? "interrupted" : "completed")
          << "\"\n";
  if (interrupted)
    summary << "interrupted_by = \"" << io::signal_name(interrupted) << "\"\n";
  if (restart)
    summary << fmt::format("restarted_from = {:.17g}\n", restart->time);
  if (!failure.empty())
  {
    std::string f = failure;
    for (auto& c : f)
      if (c == '"')
        c = '\'';
    summary << "failure = \"" << f << "\"\n";
  }
  summary << fmt::format("end_time = {:.9g}\nfinal_displacement = {:.9g}\n"
                         "final_velocity = {:.9g}\nmax_speed = {:.9g}\n"
                         "no_soil_equilibrium = {:.9g}\narrest_time = {:.9g}\n"
                         "arrest_speed = {:.9g}\narrest_criterion = \"{}\"\n"
                         "arrest_time_lower = {:.9g}\n"
                         "steps = {}\nrejected_steps = {}\n"
                         "newton_iterations = {}\nmeshes = {}\n"
                         "consolidation_steps = {}\nunknowns = {}\n"
                         "wall_time = {:.4g}\nwall_time_steps = {:.4g}\n"
                         "wall_time_output = {:.4g}\n",
                         sim.time(), sim.pipe().displacement()[1],
                         sim.pipe().velocity()[1], max_speed, w_eq[1],
                         sim.arrest_time(), spec.interaction.arrest_speed,
                         spec.flow.method == FlowMethod::augmented_lagrangian
                             ? "held rigidly: no yielded strain point in the cells "
                               "touching the pipe, |v| within the solver tolerance"
                             : "|v| < arrest_speed (regularised: the pipe creeps)",
                         sim.arrest_time_lower(), steps,
                         rejected, sim.total_newton_iterations(), sim.meshes(),
                         sim.consolidation_steps(), unknowns, wall,
                         t_flow, t_output);
  const LoopTimings& tm = sim.timings();
  summary << fmt::format(
      "wall_time_flow = {:.4g}\nwall_time_remesh = {:.4g}\n"
      "wall_time_transfer = {:.4g}\nwall_time_remesh_jump = {:.4g}\n"
      "wall_time_consolidation = {:.4g}\n"
      "wall_time_rheology = {:.4g}\nwall_time_mesh_motion = {:.4g}\n"
      "frame = \"{}\"\nmax_remesh_jump = {:.6g}\nfinal_displacement_x = {:.9g}\n"
      "transfer_failures = {}\n",
      tm.flow, tm.remesh, tm.transfer, tm.jump, tm.consolidation, tm.rheology,
      tm.motion,
      spec.interaction.mesh_policy.frame == MeshFrame::ale ? "ale" : "fixed_mesh",
      max_jump, sim.pipe().displacement()[0], sim.transfer_failures());
  if (sim.transfer_failures() > 0)
    log->warn("{} regeneration(s) could not carry the flow over and started "
              "Newton from rest",
              sim.transfer_failures());
  if (dragging)
    summary << fmt::format("drag_direction = [{:.9g}, {:.9g}]\n"
                           "drag_force_at_full_speed = {:.9g}\n"
                           "drag_force_final = {:.9g}\ndrag_force_max = {:.9g}\n"
                           "travel = {:.9g}\n",
                           e[0], e[1], F_start, rec.F_drag, F_max,
                           sim.pipe().displacement()[0] * e[0]
                               + sim.pipe().displacement()[1] * e[1]);
  io::write_text(comm, results.staged("summary.toml"), summary.str());
  // Results already written are kept, also when the run failed.
  results.commit();

  if (interrupted)
  {
    log->warn("interrupted by {} at t = {:.6g} s: the {} step(s) done are in {} "
              "(summary.toml: status = \"interrupted\"); continue with: liquepipe run "
              "{} --restart {}",
              io::signal_name(interrupted), sim.time(), steps, dir.string(),
              options.scene_file.string(), dir.string());
    code = 128 + interrupted;
  }
  else if (!failure.empty())
  {
    log->error("run stopped at t = {:.6g} s: {}", sim.time(), failure);
    log->error("the {} step(s) done are in {}/pipe.csv (summary.toml: status = "
               "\"failed\")",
               steps, dir.string());
  }
  else if (dragging)
    log->info("drag force {:.4g} N/m at full speed, {:.4g} N/m at the end (max "
              "{:.4g}); travel {:.1f} mm; {} steps ({} rejected), {} {} "
              "iterations, {} mesh(es){}; wall {:.2f} s (steps {:.2f} s, output "
              "{:.2f} s)",
              F_start, rec.F_drag, F_max,
              1e3 * (rec.w[0] * e[0] + rec.w[1] * e[1]), steps, rejected,
              sim.total_newton_iterations(), iteration_kind, sim.meshes(),
              remeshes > 0 ? fmt::format(", largest force jump at a remesh {:.2e}",
                                         max_jump)
                           : "",
              wall, t_flow, t_output);
  else
  {
    if (sim.arrest_time() >= 0 and spec.flow.method == FlowMethod::augmented_lagrangian)
      log->info("pipe held rigidly by unyielded soil from t = {:.3f} s (it stopped "
                "after t = {:.3f} s; exact yield)",
                sim.arrest_time(), sim.arrest_time_lower());
    else if (sim.arrest_time() >= 0)
      log->info("pipe arrested (|v| < {:.1e} m/s) from t = {:.3f} s",
                spec.interaction.arrest_speed, sim.arrest_time());
    else
      log->info("pipe still moving at t = {:.3f} s (v = {:.3e} m/s)", rec.t, rec.v[1]);
    log->info("final displacement {:.3f} mm (no-soil equilibrium {:.3f} mm); "
              "{} steps ({} rejected), {} {} iterations, {} mesh(es); "
              "wall {:.2f} s (steps {:.2f} s, output {:.2f} s)",
              1e3 * rec.w[1], 1e3 * w_eq[1], steps, rejected,
              sim.total_newton_iterations(), iteration_kind, sim.meshes(), wall, t_flow, t_output);
  }
  if (spec.output.plots and options.plots)
    io::run_plot_script(comm, dragging ? "plot_dragging.py" : "plot_flotation.py",
                        dir, options.quiet);
  return code;
}

} // namespace liquepipe::app
