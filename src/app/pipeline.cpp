// liquepipe pipeline: a flexible pipe as a beam over 2D soil sections
// (issue 23). read and check everything (scene/PipelineScene) → rank groups
// → the sections on their groups → the time loop (pipeline/Pipeline) →
// pipeline.csv, steps.csv, profile.csv, section_NNN/pipe.csv, summary.toml
// → plots.
#include "app/commands.h"
#include "common/Clock.h"

#include "calibration/ModelRuns.h"
#include "format/CsvTable.h"
#include "format/Results.h"
#include "format/Summary.h"
#include "format/XdmfTimeSeries.h"
#include "pipe/FieldsFile.h"
#include "pipe/PipeTable.h"
#include "pipeline/BeamFile.h"
#include "pipeline/Pipeline.h"
#include "scene/CaseFiles.h"
#include "scene/FlowScene.h"
#include "scene/PipelineScene.h"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <fstream>

#include <fmt/format.h>

namespace liquepipe::app
{

namespace
{
namespace fs = std::filesystem;

std::string section_folder(std::size_t i) { return fmt::format("section_{:03d}", i + 1); }

std::string describe_beam(const io::PipelineSpec& p)
{
  const auto& b = p.beam;
  std::string supports;
  for (const auto& s : b.supports)
  {
    supports += fmt::format("{}{} at {:g} m", supports.empty() ? "" : ", ", beam::support_kind_name(s.kind),
                            s.position);
    if (s.kind == beam::SupportKind::spring)
      supports += fmt::format(" (k = {:g} N/m, k_r = {:g} N m/rad)", s.stiffness,
                              s.rotational_stiffness);
  }
  std::string stations;
  for (std::size_t i = 0; i < p.stations.size(); ++i)
    stations += fmt::format("{}{:g}", i ? ", " : "", p.stations[i]);
  return fmt::format("  beam: L = {:g} m, EI = {:.6g} N m^2, m = {:.6g} kg/m, D = {:g} m, {} "
                     "element(s) per interval\n  supports: {}\n  stations [m]: {}",
                     b.length, b.bending_stiffness, b.mass_per_length, b.outer_diameter,
                     b.elements_per_interval, supports, stations);
}

/// The beam's nodes and stations, sorted: where profiles are written.
std::vector<double> profile_points(const beam::Beam& b)
{
  std::vector<double> s = b.nodes();
  s.insert(s.end(), b.stations().begin(), b.stations().end());
  std::sort(s.begin(), s.end());
  s.erase(std::unique(s.begin(), s.end(), [](double a, double c) { return std::abs(a - c) < 1e-12; }),
          s.end());
  return s;
}

/// The extremes of a run: |strain| and uplift, where and when.
struct Extremes
{
  double strain = 0, strain_s = 0, strain_t = 0, strain_signed = 0;
  double uplift = 0, uplift_s = 0, uplift_t = 0;
  double moment = 0, moment_s = 0, moment_t = 0;
};
} // namespace

int pipeline(MPI_Comm comm, const CommonOptions& options, int group_size)
{
  const auto t_start = Clock::now();
  calibration::RankGroups g(comm, group_size); // checks --group-size first
  // Everything, every section's scene included, is checked before any runs.
  const io::PipelineSpec spec = io::read_pipeline(options.scene_file);
  const std::size_t N = spec.stations.size();
  for (const auto& section : spec.sections)
    io::check_lu_package(spec.section_scene.string(), section.flow, g.size);
  const fs::path dir = options.out_dir ? *options.out_dir : fs::path("results") / spec.name;
  auto log = logger();
  log->info("liquepipe pipeline '{}': {} section(s) of {} on {} group(s) of {} rank(s); output "
            "to {}",
            spec.name, N, spec.section_scene.string(), g.count, g.size, dir.string());
  log->info("{}\n{}", describe_beam(spec), spec.parameters.describe());
  if (!spec.varied.empty())
    log->info("  per section: {}", io::join(spec.varied));
  if (const auto w = io::ignored_keys_warning(spec.section_scene.string(), spec.sections[0]);
      !w.empty())
    log->warn("{}", w);

  io::catch_interrupts();
  io::ResultsDirectory results(comm, dir);
  io::write_text(comm, results.staged("pipeline.toml"), spec.resolved);
  for (std::size_t i = 0; i < N; ++i)
    if (g.owner(i) == g.index and g.leader)
    {
      fs::create_directories(results.staged(section_folder(i)));
      std::ofstream(results.staged(section_folder(i)) / "scene.toml") << spec.section_texts[i];
    }
  MPI_Barrier(comm);

  std::vector<double> weight(N);
  for (std::size_t i = 0; i < N; ++i)
    weight[i] = spec.sections[i].pipe.weight()[1];
  const auto build = [&](std::size_t i, MPI_Comm group)
  {
    PipeSoilParameters s = spec.sections[i];
    InteractionParameters& ip = s.interaction;
    // The beam moves the pipe vertically; x is held (a half tank does so itself).
    if (!s.tank.half)
    {
      ip.pipe_motion.policy[0] = MotionPolicy::prescribed;
      ip.pipe_motion.velocity[0] = VelocityHistory::rest();
    }
    ip.end_time = std::max(ip.end_time, spec.parameters.end_time);
    return std::make_unique<PipeSoilInteraction>(group, s);
  };
  const auto t_setup = Clock::now();
  pipeline::Pipeline line(g, spec.beam, spec.stations, weight, spec.parameters, build);
  log->info("  sections set up in {:.2f} s", seconds_since(t_setup));

  io::CsvTable table(comm, results.staged("pipeline.csv"),
                     {"t", "step", "station", "s", "w", "v", "F_fluid", "F_net", "moment",
                      "curvature", "strain"});
  io::CsvTable steps(comm, results.staged("steps.csv"),
                     {"step", "t", "dt", "coupling_iterations", "coupling_residual", "rejected",
                      "error_estimate", "newton_iterations", "wall_time", "section_wall_time",
                      "exchange_wall_time", "w_max", "strain_max", "arrested_sections"});
  io::CsvTable profile(comm, results.staged("profile.csv"),
                       {"t", "s", "w", "moment", "curvature", "strain"});
  std::vector<std::unique_ptr<io::CsvTable>> section_tables(N);
  for (std::size_t i = 0; i < N; ++i)
    if (g.owner(i) == g.index)
      section_tables[i] = std::make_unique<io::CsvTable>(
          g.comm, results.staged(section_folder(i)) / "pipe.csv", pipe_table_columns());

  // XDMF: the beam (rank 0) and each section's fields (its group).
  std::unique_ptr<pipeline::BeamFile> beam_file;
  std::vector<std::unique_ptr<FieldsFile>> section_files(N);
  if (spec.output.xdmf)
  {
    beam_file = std::make_unique<pipeline::BeamFile>(comm, results.staged("beam.xdmf"),
                                                     line.beam());
    beam_file->write(line.beam(), 0.0);
    for (std::size_t i = 0; i < N; ++i)
      if (g.owner(i) == g.index)
        section_files[i] = std::make_unique<FieldsFile>(
            g.comm, results.staged(section_folder(i)) / "fields.xdmf");
  }
  auto write_fields = [&](double t)
  {
    if (beam_file)
      beam_file->write(line.beam(), t);
    for (std::size_t i = 0; i < N; ++i)
      if (section_files[i])
        section_files[i]->write(*line.section(i), t);
  };

  const std::vector<double> points = profile_points(line.beam());
  Extremes x;
  auto write_profile = [&](double t)
  {
    const auto p = line.beam().profile(points);
    for (std::size_t k = 0; k < points.size(); ++k)
      profile.write(profile.row()
                        .set("t", t)
                        .set("s", points[k])
                        .set("w", p.displacement[k])
                        .set("moment", p.moment[k])
                        .set("curvature", p.curvature[k])
                        .set("strain", p.strain[k]));
  };
  write_profile(0.0);
  double next_output = spec.output.interval;
  int status = 0;
  std::string failure;
  long coupling = 0;
  double arrest_time = -1;
  double section_time = 0, exchange_time = 0;
  auto last_progress = Clock::now();
  const auto t_loop = Clock::now();
  while (!line.finished())
  {
    if (const int sig = io::stop_requested(comm))
    {
      status = 128 + sig;
      failure = fmt::format("interrupted (signal {}) at t = {:.6g} s", sig, line.time());
      break;
    }
    pipeline::PipelineStep r;
    try
    {
      r = line.step();
    }
    catch (const std::exception& e)
    {
      // A failed step (PipelineFailure, on every rank), or anything else
      // the step threw: the steps done are committed either way.
      status = 2;
      failure = e.what();
      break;
    }
    coupling += r.coupling_iterations;
    section_time += r.section_time;
    exchange_time += r.exchange_time;
    const auto p = line.beam().profile(line.beam().stations());
    for (std::size_t i = 0; i < N; ++i)
      table.write(table.row()
                      .set("t", r.t)
                      .set("step", r.step)
                      .set("station", double(i + 1))
                      .set("s", spec.stations[i])
                      .set("w", r.w[i])
                      .set("v", r.v[i])
                      .set("F_fluid", r.F[i])
                      .set("F_net", r.F[i] + weight[i])
                      .set("moment", p.moment[i])
                      .set("curvature", p.curvature[i])
                      .set("strain", p.strain[i]));
    for (std::size_t i = 0; i < N; ++i)
      if (section_tables[i])
        section_tables[i]->write(pipe_table_row(*section_tables[i], line.records()[i]));
    // The extremes over the whole beam (nodes and stations).
    const auto q = line.beam().profile(points);
    double w_max = 0, e_max = 0;
    for (std::size_t k = 0; k < points.size(); ++k)
    {
      w_max = std::max(w_max, std::abs(q.displacement[k]));
      e_max = std::max(e_max, std::abs(q.strain[k]));
      if (std::abs(q.strain[k]) > x.strain)
        x.strain = std::abs(q.strain[k]), x.strain_signed = q.strain[k], x.strain_s = points[k],
        x.strain_t = r.t;
      if (std::abs(q.moment[k]) > std::abs(x.moment))
        x.moment = q.moment[k], x.moment_s = points[k], x.moment_t = r.t;
      if (q.displacement[k] > x.uplift)
        x.uplift = q.displacement[k], x.uplift_s = points[k], x.uplift_t = r.t;
    }
    steps.write(steps.row()
                    .set("step", r.step)
                    .set("t", r.t)
                    .set("dt", r.dt)
                    .set("coupling_iterations", r.coupling_iterations)
                    .set("coupling_residual", r.coupling_residual)
                    .set("rejected", r.rejected)
                    .set("error_estimate", r.error_estimate)
                    .set("newton_iterations", double(r.newton_iterations))
                    .set("wall_time", r.wall_time)
                    .set("section_wall_time", r.section_time)
                    .set("exchange_wall_time", r.exchange_time)
                    .set("w_max", w_max)
                    .set("strain_max", e_max)
                    .set("arrested_sections", r.arrested));
    // Arrested: every section's pipe held (and staying so to the end).
    if (r.arrested == int(N))
    {
      if (arrest_time < 0)
        arrest_time = r.t;
    }
    else
      arrest_time = -1;
    if (r.t >= next_output * (1 - 1e-12) or line.finished())
    {
      write_profile(r.t);
      write_fields(r.t);
      while (next_output <= r.t * (1 + 1e-12))
        next_output += spec.output.interval;
    }
    io::work_unit_done();
    if (!options.quiet() and seconds_since(last_progress) >= 2.0)
    {
      last_progress = Clock::now();
      const double elapsed = seconds_since(t_loop);
      log->info("  t = {:.4g} s of {:g} (step {}, dt {:.3g} s, {} coupling iteration(s)): "
                "max |w| {:.4g} mm, max |strain| {:.3g} %; {:.1f} s, ETA {:.0f} s",
                r.t, spec.parameters.end_time, r.step, r.dt, r.coupling_iterations, 1e3 * w_max,
                1e2 * e_max, elapsed,
                elapsed / r.t * (spec.parameters.end_time - r.t));
    }
  }

  if (beam_file)
    beam_file->close();
  for (std::size_t i = 0; i < N; ++i)
    if (section_files[i])
    {
      section_files[i]->close();
      // Also when the section wrote no output time (stopped or failed before
      // the first): dolfinx then created fields.h5 but no fields.xdmf, and the
      // merge removes the empty HDF5 file (as for `run`): no fields.h5
      // without its fields.xdmf.
      io::merge_xdmf_time_series(g.comm, results.staged(section_folder(i)) / "fields.xdmf");
    }

  io::Summary sum;
  sum.set("status", status == 0 ? "completed" : status == 2 ? "failed" : "interrupted");
  if (!failure.empty())
    sum.set("failure", failure);
  sum.set("time", line.time()).set("steps", line.steps()).set("sections", int(N));
  sum.set("groups", g.count).set("group_size", g.size);
  sum.set("coupling_iterations", double(coupling));
  sum.set("coupling_iterations_per_step", line.steps() ? double(coupling) / line.steps() : 0.0);
  sum.set("coupling_iterations_all_attempts", double(line.total_coupling_iterations()));
  sum.set("arrest_time", arrest_time);
  sum.set("max_strain", x.strain).set("max_strain_signed", x.strain_signed);
  sum.set("max_strain_s", x.strain_s).set("max_strain_t", x.strain_t);
  sum.set("max_moment", x.moment).set("max_moment_s", x.moment_s).set("max_moment_t", x.moment_t);
  sum.set("max_uplift", x.uplift).set("max_uplift_s", x.uplift_s).set("max_uplift_t", x.uplift_t);
  if (spec.output.strain_limit > 0)
  {
    sum.set("strain_limit", spec.output.strain_limit);
    sum.set("strain_limit_source", spec.output.strain_limit_source);
    sum.set("strain_utilisation", x.strain / spec.output.strain_limit);
  }
  const std::vector<double> w_end = line.beam().station_displacement();
  sum.set("w_end", w_end);
  const auto mid = line.beam().profile({0.5 * spec.beam.length});
  sum.set("w_mid_end", mid.displacement[0]);
  const double iterations = std::max(1.0, double(line.total_coupling_iterations()));
  sum.set("timing.wall", seconds_since(t_start));
  sum.set("timing.loop", seconds_since(t_loop));
  sum.set("timing.section_per_iteration", section_time / iterations);
  sum.set("timing.exchange_per_iteration", exchange_time / iterations);
  sum.write(comm, results.staged("summary.toml"), {"liquepipe pipeline: " + spec.name});
  results.commit();
  if (status == 0)
    log->info("pipeline '{}': {} steps to t = {:g} s, {:.2f} coupling iterations per step; max "
              "|strain| {:.4g} % at s = {:g} m, t = {:g} s; max uplift {:.4g} mm at s = {:g} m; "
              "wall {:.1f} s; results in {}",
              spec.name, line.steps(), line.time(),
              line.steps() ? double(coupling) / line.steps() : 0.0, 1e2 * x.strain, x.strain_s,
              x.strain_t, 1e3 * x.uplift, x.uplift_s, seconds_since(t_start), dir.string());
  else
    log->error("pipeline '{}' stopped: {}; the {} step(s) done are in {}/pipeline.csv", spec.name,
               failure, line.steps(), dir.string());
  if (options.plots)
    io::run_plot(comm, "pipeline", dir, options.quiet());
  return status;
}

} // namespace liquepipe::app
