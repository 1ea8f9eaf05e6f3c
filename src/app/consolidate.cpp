// liquepipe consolidate: the 1D re-consolidation of a liquefied layer
// (paper Eqs. 10-14). read (scene/ConsolidationScene) → step to each output
// time (isochrones.csv, timeseries.csv, dissipation.csv, fields.xdmf) until
// the end time or full re-consolidation → summary.toml → plots.
#include "app/commands.h"
#include "app/consolidate_plane.h"
#include "common/Clock.h"

#include "consolidation/Reconsolidation1D.h"
#include "format/CsvTable.h"
#include "format/Results.h"
#include "format/Summary.h"
#include "format/XdmfTimeSeries.h"
#include "scene/ConsolidationScene.h"
#include "scene/PlaneConsolidationScene.h"
#include "scene/Scene.h"

#include <chrono>
#include <cmath>
#include <sstream>

#include <dolfinx/fem/Function.h>
#include <dolfinx/io/XDMFFile.h>
#include <dolfinx/mesh/Mesh.h>
#include <fmt/format.h>

namespace liquepipe::app
{
namespace
{
namespace fs = std::filesystem;

std::string depth_column(double z)
{
  std::ostringstream s;
  s << "u_e@z=" << z;
  return s.str();
}

class ConsolidateCommand : SceneCommand
{
public:
  ConsolidateCommand(MPI_Comm comm, const CommonOptions& options, io::Scene scene,
                     const io::ConsolidateSpec& spec);
  void open_results();
  void loop();
  int finish();

private:
  ConsolidationParameters _params;
  io::ConsolidationOutput _out;
  std::unique_ptr<Reconsolidation1D> _solver;
  std::unique_ptr<io::ResultsDirectory> _results;
  std::unique_ptr<io::CsvTable> _isochrones, _timeseries, _balance;
  std::unique_ptr<dolfinx::io::XDMFFile> _xdmf;
  int _steps = 0, _newton = 0, _rejected = 0, _interrupted = 0;
  double _solve_seconds = 0;
  bool _reconsolidated = false;
  std::string _failure;
  Clock::time_point _start = Clock::now();

  void write_time_series(double t);
  void write_output(double t);
  void write_balance(double dt, int newton);
  /// Steps to t_out, one accepted step at a time (the time series has them all).
  void advance_to_output(double t_out, int& steps, int& newton, double& last_dt);
};

ConsolidateCommand::ConsolidateCommand(MPI_Comm comm, const CommonOptions& options,
                                       io::Scene scene, const io::ConsolidateSpec& spec)
    : SceneCommand(comm, options, std::move(scene)), _params(spec.column), _out(spec.output)
{
  // (read and validated before the results directory is touched)
  _name = spec.name;
  _dir = options.out_dir ? *options.out_dir : fs::path("results") / _name;
  logger()->info("liquepipe consolidate: scene '{}' from {}", _name, options.scene_file.string());
  logger()->info("{}", _params.describe());
  _solver = std::make_unique<Reconsolidation1D>(comm, _params);
  logger()->info("1D mesh: {} nodes on 0 <= z <= {} m; output to {}", _solver->num_dofs(),
                 _params.layer_thickness, _dir.string());
}

void ConsolidateCommand::open_results()
{
  _results = std::make_unique<io::ResultsDirectory>(_comm, _dir);
  io::write_text(_comm, _results->staged("scene.toml"), _scene.resolved_text());
  _isochrones = std::make_unique<io::CsvTable>(
      _comm, _results->staged("isochrones.csv"),
      std::vector<std::string>{"t", "z", "u_e", "sigma_v_eff", "p_eff", "e", "k", "E_oed"});
  std::vector<std::string> columns = {"t"};
  for (double z : _out.depths)
    columns.push_back(depth_column(z));
  _timeseries = std::make_unique<io::CsvTable>(_comm, _results->staged("timeseries.csv"), columns);
  _balance = std::make_unique<io::CsvTable>(
      _comm, _results->staged("dissipation.csv"),
      std::vector<std::string>{"t", "dt", "newton_iterations", "degree_of_dissipation",
                               "max_u_e", "settlement", "settlement_small_strain",
                               "expelled_water", "fully_reconsolidated"});
  if (_out.xdmf)
  {
    _xdmf = std::make_unique<dolfinx::io::XDMFFile>(_comm, _results->staged("fields.xdmf"), "w");
    _xdmf->write_mesh(*_solver->mesh());
  }
  write_output(0.0);
  write_time_series(0.0);
  _balance->write(_balance->row().set("t", 0.0).set("dt", 0.0).set("newton_iterations", 0.0)
                      .set("degree_of_dissipation", 0.0)
                      .set("max_u_e", _solver->max_excess_pore_pressure()).set("settlement", 0.0)
                      .set("settlement_small_strain", 0.0).set("expelled_water", 0.0)
                      .set("fully_reconsolidated", 0.0));
}

void ConsolidateCommand::write_time_series(double t)
{
  auto row = _timeseries->row().set("t", t);
  for (std::size_t i = 0; i < _out.depths.size(); ++i)
    row.set(_timeseries->columns()[i + 1], _solver->excess_pore_pressure(_out.depths[i]));
  _timeseries->write(row);
}

void ConsolidateCommand::write_output(double t)
{
  const ConsolidationProfile p = _solver->profile();
  for (std::size_t i = 0; i < p.z.size(); ++i)
    _isochrones->write(_isochrones->row().set("t", t).set("z", p.z[i]).set("u_e", p.u_e[i])
                           .set("sigma_v_eff", p.sigma_v_eff[i]).set("p_eff", p.p_eff[i])
                           .set("e", p.void_ratio[i]).set("k", p.permeability[i])
                           .set("E_oed", p.oedometer_stiffness[i]));
  if (_xdmf)
    for (auto& f : _solver->output_fields())
      _xdmf->write_function(*f, t);
}

void ConsolidateCommand::write_balance(double dt, int newton)
{
  const Reconsolidation1D& s = *_solver;
  _balance->write(_balance->row().set("t", s.time()).set("dt", dt)
                      .set("newton_iterations", newton)
                      .set("degree_of_dissipation", s.degree_of_dissipation())
                      .set("max_u_e", s.max_excess_pore_pressure()).set("settlement", s.settlement())
                      .set("settlement_small_strain", s.settlement_small_strain())
                      .set("expelled_water", s.expelled_water())
                      .set("fully_reconsolidated", _reconsolidated));
}

void ConsolidateCommand::advance_to_output(double t_out, int& steps, int& newton, double& last_dt)
{
  while (_solver->time() < t_out)
  {
    if (_steps + steps >= io::ConsolidationOutput::max_steps)
      throw ConsolidationError(fmt::format(
          "t = {:.6g} s: {} steps without the layer re-consolidating; stopping (the limit of "
          "a run). Lower time.end_time (= {:g} s) or raise consolidation_time.max_step",
          _solver->time(), _steps + steps, _out.end_time));
    const auto t0 = Clock::now();
    // advance_to() picks its own steps; ask for one step's worth at a time.
    const AdvanceStats s = _solver->advance_one_step(t_out);
    _solve_seconds += seconds_since(t0);
    steps += s.steps;
    newton += s.newton_iterations;
    _rejected += s.rejected;
    last_dt = s.last_step;
    _reconsolidated = _solver->fully_reconsolidated();
    write_time_series(_solver->time());
    write_balance(s.last_step, s.newton_iterations);
    io::work_unit_done(); // --stop-after-steps
    if ((_interrupted = io::stop_requested(_comm)) or _reconsolidated)
      break;
  }
}

/// To each output time in turn, until the end time, full re-consolidation
/// (the state is final) or SIGINT/SIGTERM (after the step in progress). One
/// progress line per output time (every 2 s of wall time when there are
/// more than 200 outputs).
void ConsolidateCommand::loop()
{
  const auto t_loop = Clock::now();
  auto last_progress = Clock::now();
  double t_prev = 0;
  const bool every_output = _out.end_time / _out.interval <= 200;
  try
  {
    while (_solver->time() < _out.end_time and !_reconsolidated and !_interrupted)
    {
      int steps = 0, newton = 0;
      double last_dt = 0;
      advance_to_output(_out.next_time(t_prev), steps, newton, last_dt);
      _steps += steps;
      _newton += newton;
      t_prev = _solver->time();
      write_output(_solver->time());
      if (!(seconds_since(last_progress) >= 2.0 or every_output
            or _solver->time() >= _out.end_time or _reconsolidated or _interrupted))
        continue;
      last_progress = Clock::now();
      // Done: by time, or by the dissipation when that is further (the run
      // stops at full re-consolidation, usually long before a far end time).
      const double done = std::max(_solver->time() / _out.end_time, _solver->degree_of_dissipation());
      const double elapsed = seconds_since(t_loop);
      logger()->info("t = {:9.3f} s  dt = {:8.3g} s  steps {:4d}  Newton {:4d}  max u_e = {:9.2f} "
                     "Pa  U = {:6.2f} %  ETA {}",
                     _solver->time(), last_dt, steps, newton, _solver->max_excess_pore_pressure(),
                     100 * _solver->degree_of_dissipation(),
                     done >= 1 or _reconsolidated
                         ? std::string("0 s")
                         : fmt::format("{:.0f} s", elapsed / std::max(done, 1e-9) * (1 - done)));
    }
  }
  catch (const ConsolidationError& e)
  {
    _failure = e.what(); // the steps done are kept (committed, status "failed")
  }
}

int ConsolidateCommand::finish()
{
  auto log = logger();
  const Reconsolidation1D& s = *_solver;
  if (_reconsolidated and s.time() < _out.end_time)
    log->info("fully re-consolidated at t = {:.6g} s (U = {:.6f} %, max |u_e| <= {:g} of the "
              "initial maximum): the state is final, stopping before time.end_time = {:g} s "
              "(dissipation.csv: fully_reconsolidated = 1)",
              s.time(), 100 * s.degree_of_dissipation(),
              Reconsolidation1D::reconsolidated_tolerance, _out.end_time);
  if (_xdmf)
  {
    _xdmf->close();
    io::merge_xdmf_time_series(_comm, _results->staged("fields.xdmf"));
  }
  const double balance_error = std::abs(s.settlement() - s.expelled_water())
                               / std::max(std::abs(s.expelled_water()), 1e-300);
  log->info("done: {} steps ({} rejected), {} Newton iterations; solve {:.3f} s, total {:.3f} s",
            _steps, _rejected, _newton, _solve_seconds, seconds_since(_start));
  log->info("final: U = {:.3f} %, settlement {:.6g} m, expelled water {:.6g} m (balance error "
            "{:.2e})",
            100 * s.degree_of_dissipation(), s.settlement(), s.expelled_water(), balance_error);
  io::Summary sum;
  sum.set("status", !_failure.empty() ? "failed" : _interrupted ? "interrupted" : "completed");
  if (!_failure.empty())
    sum.set("failure", _failure);
  sum.set("end_time", s.time()).set("requested_end_time", _out.end_time);
  sum.set("fully_reconsolidated", _reconsolidated);
  sum.set("degree_of_dissipation", s.degree_of_dissipation()).set("settlement", s.settlement());
  sum.set("steps", _steps);
  sum.write(_comm, _results->staged("summary.toml"), {"liquepipe consolidate summary (SI units)"});
  _isochrones.reset();
  _timeseries.reset();
  _balance.reset();
  _results->commit();
  if (!_failure.empty())
  {
    log->error("consolidation stopped at t = {:.6g} s: {}", s.time(), _failure);
    log->error("the {} step(s) done are in {} (summary.toml: status = \"failed\")", _steps,
               _dir.string());
    return 2;
  }
  if (_interrupted)
  {
    log->warn("interrupted by {} at t = {:.6g} s: the {} step(s) done are in {} (summary.toml: "
              "status = \"interrupted\")",
              io::signal_name(_interrupted), s.time(), _steps, _dir.string());
    return 128 + _interrupted;
  }
  if (_out.plots and _options.plots
      and io::run_plot(_comm, "consolidation", _dir, _options.quiet()))
    log->info("plots written to {}", _dir.string());
  log->info("results in {}", _dir.string());
  return 0;
}
} // namespace

int consolidate(MPI_Comm comm, const CommonOptions& options)
{
  io::Scene scene = io::Scene::from_file(options.scene_file);
  // Read and validate everything before touching the results directory
  // (the reader of a study's cases too).
  io::ConsolidateSpec spec = io::read_consolidate(scene);
  // The paper's column model, or the plane model (a room of its own).
  if (spec.plane)
    return consolidate_plane(comm, options, std::move(scene), spec.name, std::move(*spec.plane));
  // Stop when the layer has fully re-consolidated (the state is final) or
  // at end_time, whichever comes first; SIGINT/SIGTERM stop after the step.
  ConsolidateCommand command(comm, options, std::move(scene), spec);
  return open_loop_finish(command);
}

} // namespace liquepipe::app
