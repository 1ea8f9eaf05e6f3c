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
#include <array>
#include <cmath>
#include <csignal>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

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

/// A pipeline in progress: read and check → results folder → the sections
/// set up on their groups → tables and fields → the time loop → summary →
/// report.
class PipelineCommand
{
public:
  /// Reads and checks everything, every section's scene included.
  PipelineCommand(MPI_Comm comm, const CommonOptions& options, int group_size);
  void announce() const;
  void open_results();
  void set_up();
  void open_outputs();
  void loop();
  void close_outputs();
  void write_summary();
  int report();

private:
  /// pipeline.csv, the sections' pipe.csv and steps.csv rows of step `r`,
  /// the extremes so far; the largest |w| and |strain| of the step.
  std::array<double, 2> record(const pipeline::PipelineStep& r);
  void write_profile(double t);
  void write_fields(double t);
  void progress(const pipeline::PipelineStep& r, double w_max, double e_max);

  MPI_Comm _comm;
  const CommonOptions& _options;
  Clock::time_point _start = Clock::now();
  calibration::RankGroups _groups; ///< (before the line: it refers to them)
  io::PipelineSpec _spec;
  std::size_t _N;
  fs::path _dir;
  std::unique_ptr<io::ResultsDirectory> _results;
  std::vector<double> _weight;
  std::unique_ptr<pipeline::Pipeline> _line;
  std::unique_ptr<io::CsvTable> _table, _steps, _profile;
  std::vector<std::unique_ptr<io::CsvTable>> _section_tables;
  /// XDMF: the beam (rank 0) and each section's fields (its group).
  std::unique_ptr<pipeline::BeamFile> _beam_file;
  std::vector<std::unique_ptr<FieldsFile>> _section_files;
  std::vector<double> _points; ///< where profiles are written
  Extremes _x;
  int _status = 0;
  std::string _failure;
  long _coupling = 0;
  double _arrest_time = -1;
  double _section_time = 0, _exchange_time = 0;
  Clock::time_point _t_loop;
};

PipelineCommand::PipelineCommand(MPI_Comm comm, const CommonOptions& options, int group_size)
    : _comm(comm), _options(options),
      _groups(comm, group_size), // checks --group-size first
      _spec(io::read_pipeline(options.scene_file)), _N(_spec.stations.size()),
      _dir(options.out_dir ? *options.out_dir : fs::path("results") / _spec.name)
{
  for (const auto& section : _spec.sections)
    io::check_lu_package(_spec.section_scene.string(), section.flow, _groups.size);
}

void PipelineCommand::announce() const
{
  auto log = logger();
  log->info("liquepipe pipeline '{}': {} section(s) of {} on {} group(s) of {} rank(s); output "
            "to {}",
            _spec.name, _N, _spec.section_scene.string(), _groups.count, _groups.size,
            _dir.string());
  log->info("{}\n{}", describe_beam(_spec), _spec.parameters.describe());
  if (!_spec.varied.empty())
    log->info("  per section: {}", io::join(_spec.varied));
  if (const auto w = io::ignored_keys_warning(_spec.section_scene.string(), _spec.sections[0]);
      !w.empty())
    log->warn("{}", w);
}

/// The results folder with the resolved pipeline file and each section's
/// folder and scene (written by its group's leader).
void PipelineCommand::open_results()
{
  _results = std::make_unique<io::ResultsDirectory>(_comm, _dir);
  io::write_text(_comm, _results->staged("pipeline.toml"), _spec.resolved);
  for (std::size_t i = 0; i < _N; ++i)
    if (_groups.owner(i) == _groups.index and _groups.leader)
    {
      fs::create_directories(_results->staged(section_folder(i)));
      std::ofstream(_results->staged(section_folder(i)) / "scene.toml") << _spec.section_texts[i];
    }
  MPI_Barrier(_comm);
}

/// The sections on their groups, each its run scene driven by the beam.
void PipelineCommand::set_up()
{
  _weight.resize(_N);
  for (std::size_t i = 0; i < _N; ++i)
    _weight[i] = _spec.sections[i].pipe.weight()[1];
  const auto build = [&](std::size_t i, MPI_Comm group)
  {
    PipeSoilParameters s = _spec.sections[i];
    InteractionParameters& ip = s.interaction;
    // The beam moves the pipe vertically; x is held (a half tank does so itself).
    if (!s.tank.half)
    {
      ip.pipe_motion.policy[0] = MotionPolicy::prescribed;
      ip.pipe_motion.velocity[0] = VelocityHistory::rest();
    }
    ip.end_time = std::max(ip.end_time, _spec.parameters.end_time);
    return std::make_unique<PipeSoilInteraction>(group, s);
  };
  const auto t_setup = Clock::now();
  _line = std::make_unique<pipeline::Pipeline>(_groups, _spec.beam, _spec.stations, _weight,
                                               _spec.parameters, build);
  logger()->info("  sections set up in {:.2f} s", seconds_since(t_setup));
}

/// The tables, the fields files and the profile at t = 0.
void PipelineCommand::open_outputs()
{
  _table = std::make_unique<io::CsvTable>(
      _comm, _results->staged("pipeline.csv"),
      std::vector<std::string>{"t", "step", "station", "s", "w", "v", "F_fluid", "F_net",
                               "moment", "curvature", "strain"});
  _steps = std::make_unique<io::CsvTable>(
      _comm, _results->staged("steps.csv"),
      std::vector<std::string>{"step", "t", "dt", "coupling_iterations", "coupling_residual",
                               "rejected", "error_estimate", "newton_iterations", "wall_time",
                               "section_wall_time", "exchange_wall_time", "w_max", "strain_max",
                               "arrested_sections"});
  _profile = std::make_unique<io::CsvTable>(
      _comm, _results->staged("profile.csv"),
      std::vector<std::string>{"t", "s", "w", "moment", "curvature", "strain"});
  _section_tables.resize(_N);
  for (std::size_t i = 0; i < _N; ++i)
    if (_groups.owner(i) == _groups.index)
      _section_tables[i] = std::make_unique<io::CsvTable>(
          _groups.comm, _results->staged(section_folder(i)) / "pipe.csv", pipe_table_columns());
  _section_files.resize(_N);
  if (_spec.output.xdmf)
  {
    _beam_file = std::make_unique<pipeline::BeamFile>(_comm, _results->staged("beam.xdmf"),
                                                      _line->beam());
    _beam_file->write(_line->beam(), 0.0);
    for (std::size_t i = 0; i < _N; ++i)
      if (_groups.owner(i) == _groups.index)
        _section_files[i] = std::make_unique<FieldsFile>(
            _groups.comm, _results->staged(section_folder(i)) / "fields.xdmf");
  }
  _points = profile_points(_line->beam());
  write_profile(0.0);
}

void PipelineCommand::write_fields(double t)
{
  if (_beam_file)
    _beam_file->write(_line->beam(), t);
  for (std::size_t i = 0; i < _N; ++i)
    if (_section_files[i])
      _section_files[i]->write(*_line->section(i), t);
}

void PipelineCommand::write_profile(double t)
{
  const auto p = _line->beam().profile(_points);
  for (std::size_t k = 0; k < _points.size(); ++k)
    _profile->write(_profile->row()
                        .set("t", t)
                        .set("s", _points[k])
                        .set("w", p.displacement[k])
                        .set("moment", p.moment[k])
                        .set("curvature", p.curvature[k])
                        .set("strain", p.strain[k]));
}

std::array<double, 2> PipelineCommand::record(const pipeline::PipelineStep& r)
{
  const pipeline::Pipeline& line = *_line;
  const auto p = line.beam().profile(line.beam().stations());
  for (std::size_t i = 0; i < _N; ++i)
    _table->write(_table->row()
                      .set("t", r.t)
                      .set("step", r.step)
                      .set("station", double(i + 1))
                      .set("s", _spec.stations[i])
                      .set("w", r.w[i])
                      .set("v", r.v[i])
                      .set("F_fluid", r.F[i])
                      .set("F_net", r.F[i] + _weight[i])
                      .set("moment", p.moment[i])
                      .set("curvature", p.curvature[i])
                      .set("strain", p.strain[i]));
  for (std::size_t i = 0; i < _N; ++i)
    if (_section_tables[i])
      _section_tables[i]->write(pipe_table_row(*_section_tables[i], line.records()[i]));
  // The extremes over the whole beam (nodes and stations).
  const auto q = line.beam().profile(_points);
  double w_max = 0, e_max = 0;
  for (std::size_t k = 0; k < _points.size(); ++k)
  {
    w_max = std::max(w_max, std::abs(q.displacement[k]));
    e_max = std::max(e_max, std::abs(q.strain[k]));
    if (std::abs(q.strain[k]) > _x.strain)
      _x.strain = std::abs(q.strain[k]), _x.strain_signed = q.strain[k],
      _x.strain_s = _points[k], _x.strain_t = r.t;
    if (std::abs(q.moment[k]) > std::abs(_x.moment))
      _x.moment = q.moment[k], _x.moment_s = _points[k], _x.moment_t = r.t;
    if (q.displacement[k] > _x.uplift)
      _x.uplift = q.displacement[k], _x.uplift_s = _points[k], _x.uplift_t = r.t;
  }
  _steps->write(_steps->row()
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
  return {w_max, e_max};
}

void PipelineCommand::progress(const pipeline::PipelineStep& r, double w_max, double e_max)
{
  const double elapsed = seconds_since(_t_loop);
  logger()->info("  t = {:.4g} s of {:g} (step {}, dt {:.3g} s, {} coupling iteration(s)): "
                 "max |w| {:.4g} mm, max |strain| {:.3g} %; {:.1f} s, ETA {:.0f} s",
                 r.t, _spec.parameters.end_time, r.step, r.dt, r.coupling_iterations,
                 1e3 * w_max, 1e2 * e_max, elapsed,
                 elapsed / r.t * (_spec.parameters.end_time - r.t));
}

/// The time loop. SIGINT/SIGTERM stop it after the step in progress; a
/// failed step ends it; either way the steps done are kept.
void PipelineCommand::loop()
{
  pipeline::Pipeline& line = *_line;
  double next_output = _spec.output.interval;
  auto last_progress = Clock::now();
  _t_loop = Clock::now();
  while (!line.finished())
  {
    if (const int sig = io::stop_requested(_comm))
    {
      _status = 128 + sig;
      _failure = fmt::format("interrupted (signal {}) at t = {:.6g} s", sig, line.time());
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
      _status = 2;
      _failure = e.what();
      break;
    }
    _coupling += r.coupling_iterations;
    _section_time += r.section_time;
    _exchange_time += r.exchange_time;
    const auto [w_max, e_max] = record(r);
    // Arrested: every section's pipe held (and staying so to the end).
    if (r.arrested == int(_N))
    {
      if (_arrest_time < 0)
        _arrest_time = r.t;
    }
    else
      _arrest_time = -1;
    if (r.t >= next_output * (1 - 1e-12) or line.finished())
    {
      write_profile(r.t);
      write_fields(r.t);
      while (next_output <= r.t * (1 + 1e-12))
        next_output += _spec.output.interval;
    }
    io::work_unit_done();
    if (!_options.quiet() and seconds_since(last_progress) >= 2.0)
    {
      last_progress = Clock::now();
      progress(r, w_max, e_max);
    }
  }
}

void PipelineCommand::close_outputs()
{
  if (_beam_file)
    _beam_file->close();
  for (std::size_t i = 0; i < _N; ++i)
    if (_section_files[i])
    {
      _section_files[i]->close();
      // Also when the section wrote no output time (stopped or failed before
      // the first): dolfinx then created fields.h5 but no fields.xdmf, and the
      // merge removes the empty HDF5 file (as for `run`): no fields.h5
      // without its fields.xdmf.
      io::merge_xdmf_time_series(_groups.comm,
                                 _results->staged(section_folder(i)) / "fields.xdmf");
    }
}

void PipelineCommand::write_summary()
{
  const pipeline::Pipeline& line = *_line;
  io::Summary sum;
  sum.set("status", _status == 0 ? "completed" : _status == 2 ? "failed" : "interrupted");
  if (!_failure.empty())
    sum.set("failure", _failure);
  sum.set("time", line.time()).set("steps", line.steps()).set("sections", int(_N));
  sum.set("groups", _groups.count).set("group_size", _groups.size);
  sum.set("coupling_iterations", double(_coupling));
  sum.set("coupling_iterations_per_step", line.steps() ? double(_coupling) / line.steps() : 0.0);
  sum.set("coupling_iterations_all_attempts", double(line.total_coupling_iterations()));
  sum.set("arrest_time", _arrest_time);
  sum.set("max_strain", _x.strain).set("max_strain_signed", _x.strain_signed);
  sum.set("max_strain_s", _x.strain_s).set("max_strain_t", _x.strain_t);
  sum.set("max_moment", _x.moment).set("max_moment_s", _x.moment_s);
  sum.set("max_moment_t", _x.moment_t);
  sum.set("max_uplift", _x.uplift).set("max_uplift_s", _x.uplift_s);
  sum.set("max_uplift_t", _x.uplift_t);
  if (_spec.output.strain_limit > 0)
  {
    sum.set("strain_limit", _spec.output.strain_limit);
    sum.set("strain_limit_source", _spec.output.strain_limit_source);
    sum.set("strain_utilisation", _x.strain / _spec.output.strain_limit);
  }
  const std::vector<double> w_end = line.beam().station_displacement();
  sum.set("w_end", w_end);
  const auto mid = line.beam().profile({0.5 * _spec.beam.length});
  sum.set("w_mid_end", mid.displacement[0]);
  const double iterations = std::max(1.0, double(line.total_coupling_iterations()));
  sum.set("timing.wall", seconds_since(_start));
  sum.set("timing.loop", seconds_since(_t_loop));
  sum.set("timing.section_per_iteration", _section_time / iterations);
  sum.set("timing.exchange_per_iteration", _exchange_time / iterations);
  sum.write(_comm, _results->staged("summary.toml"), {"liquepipe pipeline: " + _spec.name});
  _results->commit();
}

int PipelineCommand::report()
{
  const pipeline::Pipeline& line = *_line;
  auto log = logger();
  if (_status == 0)
    log->info("pipeline '{}': {} steps to t = {:g} s, {:.2f} coupling iterations per step; max "
              "|strain| {:.4g} % at s = {:g} m, t = {:g} s; max uplift {:.4g} mm at s = {:g} m; "
              "wall {:.1f} s; results in {}",
              _spec.name, line.steps(), line.time(),
              line.steps() ? double(_coupling) / line.steps() : 0.0, 1e2 * _x.strain,
              _x.strain_s, _x.strain_t, 1e3 * _x.uplift, _x.uplift_s, seconds_since(_start),
              _dir.string());
  else
    log->error("pipeline '{}' stopped: {}; the {} step(s) done are in {}/pipeline.csv",
               _spec.name, _failure, line.steps(), _dir.string());
  if (_options.plots)
    io::run_plot(_comm, "pipeline", _dir, _options.quiet());
  return _status;
}
} // namespace

int pipeline(MPI_Comm comm, const CommonOptions& options, int group_size)
{
  PipelineCommand command(comm, options, group_size);
  command.announce();
  // SIGINT/SIGTERM from here on stop the pipeline after the step in
  // progress, with the steps done committed.
  io::catch_interrupts();
  command.open_results();
  command.set_up();
  command.open_outputs();
  command.loop();
  command.close_outputs();
  command.write_summary();
  return command.report();
}

} // namespace liquepipe::app
