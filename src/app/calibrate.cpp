// liquepipe calibrate: fit scene parameters (η0, A_η, ...) to a measured
// curve w(t) or F(t) by bounded Levenberg–Marquardt least squares with
// finite-difference Jacobians, the runs of one Jacobian (or of several
// damping trials) spread over groups of MPI ranks.
//
// The misfit is S(p) = 1/2 Σ_k w_k (y(t_k; p) − d_k)², y being a pipe.csv
// column of `liquepipe run` linearly interpolated to the data times t_k.
// The method (src/calibration/LeastSquares), the run scheduler
// (ModelRuns) and the statistics (Statistics) live in the calibration
// module; this driver connects them to `liquepipe run` and writes the
// results: read → check → fit → statistics → write → report.
#include "app/cases.h"
#include "app/commands.h"
#include "common/Clock.h"

#include "calibration/LeastSquares.h"
#include "calibration/ModelRuns.h"
#include "calibration/Statistics.h"
#include "format/CsvTable.h"
#include "format/Results.h"
#include "format/Summary.h"
#include "pipe/PipeTable.h"
#include "scene/CalibrationFile.h"
#include "scene/CaseFiles.h"
#include "scene/RunScene.h"
#include "scene/Scene.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>

#include <fmt/format.h>
#include <toml++/toml.h>

namespace liquepipe::app
{

namespace
{
namespace fs = std::filesystem;
constexpr double nan = std::numeric_limits<double>::quiet_NaN();
constexpr double inf = std::numeric_limits<double>::infinity();

/// One run of the model, as calibration.csv lists it.
struct Run
{
  std::vector<double> p, y; ///< parameters; the model at the data times
  std::string purpose;      ///< start, jacobian, trial
  int iteration = 0, code = 0;
  double wall = 0, cost = inf;
  std::string error;
  bool ok() const { return code == 0 and std::isfinite(cost); }
};

/// The model curve of a finished run at the data times, linearly
/// interpolated (NaN where the run does not reach a data time); `problem`
/// says what is wrong with the run's table, if anything.
std::vector<double> model_curve(const fs::path& pipe_csv, const io::CalibrationSpec& s,
                                std::string& problem)
{
  std::vector<double> y(s.t.size(), nan);
  io::CsvData data;
  try
  {
    data = io::CsvData::read(pipe_csv);
  }
  catch (const std::exception&)
  {
    problem = pipe_csv.string() + " is missing";
    return y;
  }
  const int ti = data.column("t"), qi = data.column(s.quantity);
  if (ti < 0 or qi < 0)
  {
    problem = pipe_csv.string() + " has no column " + s.quantity;
    return y;
  }
  std::vector<double> T, Q;
  for (std::size_t r = 0; r < data.rows(); ++r)
  {
    const double tv = data.number(r, ti), qv = data.number(r, qi);
    if (!std::isfinite(tv) or std::isnan(qv))
    {
      problem = fmt::format("{} line {}: column {} is not a number", pipe_csv.string(),
                            data.line(r), std::isfinite(tv) ? s.quantity : std::string("t"));
      return std::vector<double>(s.t.size(), nan);
    }
    T.push_back(tv);
    Q.push_back(qv);
  }
  if (T.empty())
  {
    problem = pipe_csv.string() + " has no steps";
    return y;
  }
  // The run starts at rest at t = 0: w = 0 there; other quantities are
  // extrapolated flat from the first step.
  const bool zero_at_start = s.quantity == "w_x" or s.quantity == "w_y" or s.quantity == "travel";
  for (std::size_t k = 0; k < s.t.size(); ++k)
  {
    const double tk = s.t[k];
    if (tk > T.back() * (1 + 1e-12) + 1e-12)
      continue;
    auto it = std::lower_bound(T.begin(), T.end(), tk);
    if (it == T.begin())
      y[k] = zero_at_start and tk < T[0] ? Q[0] * tk / T[0] : Q[0];
    else if (it == T.end())
      y[k] = Q.back();
    else
    {
      const std::size_t j = it - T.begin();
      const double f = (tk - T[j - 1]) / (T[j] - T[j - 1]);
      y[k] = Q[j - 1] + f * (Q[j] - Q[j - 1]);
    }
  }
  if (!std::isfinite(y.back()))
    problem = fmt::format("the run ended at t = {:g} s, before the last data time {:g} s",
                          T.back(), s.t.back());
  return y;
}

/// A calibration in progress: the spec, the rank groups, the results
/// folder and every run so far.
class Calibration
{
public:
  Calibration(MPI_Comm comm, const CommonOptions& options, int group_size)
      : _comm(comm), _options(options), _groups(comm, group_size),
        _s(io::read_calibration(options.scene_file)), _base(io::calibration_base_scene(_s))
  {
    MPI_Comm_rank(comm, &_rank);
  }

  void check_scenes() const;
  void open_results();
  calibration::LeastSquaresResult fit();
  calibration::FitStatistics statistics(const calibration::LeastSquaresResult& r) const;
  void write(const calibration::LeastSquaresResult& r, const calibration::FitStatistics& st);
  int report(const calibration::LeastSquaresResult& r, const calibration::FitStatistics& st);

private:
  MPI_Comm _comm;
  const CommonOptions& _options;
  int _rank = 0;
  calibration::RankGroups _groups;
  io::CalibrationSpec _s;
  toml::table _base;
  fs::path _dir, _runs;
  std::unique_ptr<io::ResultsDirectory> _results;
  std::vector<Run> _history;
  int _reused = 0, _interrupted = 0;
  Clock::time_point _start = Clock::now();

  std::size_t n() const { return _s.parameters.size(); }
  std::size_t m() const { return _s.t.size(); }
  std::vector<double> to_p(const Eigen::VectorXd& x) const;
  double rms(double cost) const { return std::sqrt(2 * cost / double(m())); }
  std::string unit() const { return pipe_column_unit(_s.quantity); }
  double resolution() const;
  std::vector<calibration::Residual> evaluate(const std::vector<calibration::Point>& batch);
  calibration::RunOutcome run_one(std::size_t id, const std::vector<double>& p, MPI_Comm group);
  void log_start() const;
};

std::vector<double> Calibration::to_p(const Eigen::VectorXd& x) const
{
  std::vector<double> p(n());
  for (std::size_t i = 0; i < n(); ++i)
    p[i] = std::clamp(x[i] * _s.parameters[i].scale, _s.parameters[i].lower,
                      _s.parameters[i].upper);
  return p;
}

double Calibration::resolution() const
{
  const auto [lo, hi] = std::minmax_element(_s.d.begin(), _s.d.end());
  return _s.resolution * (*hi - *lo);
}

/// The scene at the start and at each bound must be one `run` accepts, and
/// the data must end before the scene does.
void Calibration::check_scenes() const
{
  std::vector<double> start(n());
  for (std::size_t i = 0; i < n(); ++i)
    start[i] = _s.parameters[i].start;
  for (int corner = -1; corner < int(n()) * 2; ++corner)
  {
    std::vector<double> p = start;
    if (corner >= 0)
      p[corner / 2] = corner % 2 ? _s.parameters[corner / 2].upper : _s.parameters[corner / 2].lower;
    try
    {
      cases::check_scene("run", io::calibration_scene_text(_base, _s, p, true), _s.scene.string());
    }
    catch (const std::exception& e)
    {
      if (corner < 0)
        throw std::runtime_error(fmt::format("{}: the base scene with the start values is "
                                             "refused: {}",
                                             _s.file.string(), e.what()));
      io::refuse(_s.file,
                 fmt::format("parameters.\"{}\".{}", _s.parameters[corner / 2].key,
                             corner % 2 ? "upper" : "lower"),
                 fmt::format("{:g}: the scene refuses it: {}", p[corner / 2], e.what()));
    }
  }
  io::Scene scene
      = io::Scene::from_string(io::calibration_scene_text(_base, _s, start, true), _s.scene.string());
  const double end_time = io::read_run(scene).interaction.end_time;
  if (_s.t.back() > end_time * (1 + 1e-12))
    io::refuse(_s.file, "data",
               fmt::format("the last data time {:g} s is after the scene's time.end_time = "
                           "{:g} s ({}): set data.window or raise time.end_time",
                           _s.t.back(), end_time, _s.scene.string()));
}

/// The results folder and its runs/: replaced, or with --resume kept, so
/// that completed runs of the same scene text are read instead of rerun
/// (the method is deterministic for a given number of rank groups: an
/// interrupted calibration, or one continued with a larger max_runs,
/// retraces its path).
void Calibration::open_results()
{
  _dir = _options.out_dir ? *_options.out_dir : fs::path("results") / _s.name;
  _results = std::make_unique<io::ResultsDirectory>(_comm, _dir);
  _runs = _dir / "runs";
  if (_rank == 0)
  {
    if (!_options.resume)
      fs::remove_all(_runs);
    fs::create_directories(_runs);
  }
  MPI_Barrier(_comm);
  log_start();
}

void Calibration::log_start() const
{
  std::string ps;
  for (auto& p : _s.parameters)
    ps += fmt::format("\n  {} = {:g} in [{:g}, {:g}]", p.key, p.start, p.lower, p.upper);
  logger()->info("liquepipe calibrate '{}': scene {}, {} data points of {} from {} (t in "
                 "[{:g}, {:g}] s); parameters:{}",
                 _s.name, _s.scene.string(), m(), _s.quantity, _s.data_file.string(),
                 _s.t.front(), _s.t.back(), ps);
  logger()->info("method: bounded Levenberg-Marquardt, forward differences (step {:g}), "
                 "tolerance {:g}, at most {} runs, on {} group(s) of {} rank(s); sigma: {}; "
                 "output to {}",
                 _s.difference_step, _s.tolerance, _s.max_runs, _groups.count, _groups.size,
                 _s.sigma > 0 ? fmt::format("{:g} (data.sigma)", _s.sigma)
                              : std::string("estimated from the residual"),
                 _dir.string());
}

/// One run of the scene at p on a group (its leader returns the curve).
calibration::RunOutcome Calibration::run_one(std::size_t id, const std::vector<double>& p,
                                             MPI_Comm group)
{
  const fs::path input = _runs / fmt::format("run_{:03d}.toml", id);
  const fs::path out = _runs / fmt::format("run_{:03d}", id);
  const std::string text = io::calibration_scene_text(_base, _s, p, true);
  calibration::RunOutcome o;
  // A signal stops the batch before its next run (collective in the group).
  if (const int sig = io::stop_requested(group))
  {
    o.code = 128 + sig;
    o.message = "not run: " + io::signal_name(sig);
    return o;
  }
  // --resume: a completed run of the same scene text is read, not rerun.
  double earlier = -1;
  if (_options.resume and _groups.leader)
  {
    std::ifstream in(input);
    const std::string old((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in and old == text and fs::exists(out / "pipe.csv"))
      try
      {
        const toml::table sum = toml::parse_file((out / "summary.toml").string());
        if (sum["status"].value_or(std::string()) == "completed")
          earlier = sum["wall_time"].value_or(0.0);
      }
      catch (const std::exception&)
      {
      }
  }
  MPI_Bcast(&earlier, 1, MPI_DOUBLE, 0, group);
  cases::CaseResult r;
  if (earlier >= 0)
    r.wall = earlier, _reused += _groups.leader;
  else
    r = cases::run_case(group, "run", text, input, out, _options);
  o.code = r.code;
  o.wall = r.wall;
  o.message = r.error;
  if (!_groups.leader)
    return o;
  if (r.code == 0)
    o.values = model_curve(out / "pipe.csv", _s, o.message);
  else if (o.message.empty())
  {
    // A run that stopped (exit 2/3) says why in its summary.toml.
    o.message = fmt::format("exit code {}", r.code);
    try
    {
      const toml::table sum = toml::parse_file((out / "summary.toml").string());
      o.message += ": " + sum["failure"].value_or(std::string("see its log"));
    }
    catch (const std::exception&)
    {
    }
  }
  return o;
}

/// A batch of points over the rank groups; every rank gets every residual.
std::vector<calibration::Residual>
Calibration::evaluate(const std::vector<calibration::Point>& batch)
{
  const std::size_t first = _history.size();
  std::vector<std::vector<double>> ps;
  for (auto& point : batch)
    ps.push_back(to_p(point.x));
  const auto outcomes = calibration::run_batch(
      _groups, batch.size(), m(),
      [&](std::size_t b, MPI_Comm group) { return run_one(first + b + 1, ps[b], group); });
  std::vector<calibration::Residual> out;
  for (std::size_t b = 0; b < batch.size(); ++b)
  {
    Run run{ps[b], outcomes[b].values, batch[b].purpose, batch[b].iteration, outcomes[b].code,
            outcomes[b].wall, inf, outcomes[b].message};
    calibration::Residual res;
    res.id = _history.size();
    res.r.resize(m());
    for (std::size_t k = 0; k < m(); ++k)
      res.r[k] = std::sqrt(_s.w[k]) * (run.y[k] - _s.d[k]);
    if (run.code == 0)
      run.cost = std::isfinite(res.r.squaredNorm()) ? 0.5 * res.r.squaredNorm() : inf;
    res.ok = run.ok();
    res.error = run.error.empty() ? fmt::format("exit code {}", run.code) : run.error;
    if (run.code == 130 or run.code == 143)
      _interrupted = run.code;
    _history.push_back(run);
    out.push_back(res);
  }
  if (first == 0 and !_history.empty())
  {
    const Run& start = _history.front();
    if (start.ok())
      logger()->info("[calibrate] start: rms misfit {:.6g} {} (run 1 in {:.1f} s)",
                     rms(start.cost), unit(), start.wall);
    else
      logger()->error("the run at the start values failed ({}): see {}", out.front().error,
                      (_runs / "run_001").string());
  }
  if (const int sig = io::stop_requested(_comm))
    _interrupted = 128 + sig;
  return out;
}

calibration::LeastSquaresResult Calibration::fit()
{
  const std::size_t np = n();
  Eigen::VectorXd x0(np), lo(np), hi(np);
  calibration::LeastSquaresOptions o;
  for (std::size_t i = 0; i < np; ++i)
  {
    const auto& p = _s.parameters[i];
    x0[i] = p.start / p.scale;
    lo[i] = p.lower / p.scale;
    hi[i] = p.upper / p.scale;
    o.names.push_back(p.key);
  }
  o.difference_step = _s.difference_step;
  o.tolerance = _s.tolerance;
  o.damping = _s.damping;
  o.max_evaluations = _s.max_runs;
  o.trials_per_batch = _groups.count;
  calibration::LeastSquaresModel model;
  model.evaluate = [this](const std::vector<calibration::Point>& b) { return evaluate(b); };
  model.interrupted = [this] { return _interrupted; };
  model.on_step = [this](int it, double before, double after, double lambda,
                         const Eigen::VectorXd& x)
  {
    std::string ps;
    const std::vector<double> p = to_p(x);
    for (std::size_t i = 0; i < n(); ++i)
      ps += fmt::format(", {} = {:.6g}", _s.parameters[i].short_name(), p[i]);
    logger()->info("[calibrate] iteration {}: rms misfit {:.6g} -> {:.6g} {}{} (lambda {:.1e}; "
                   "{} runs of {}, {:.0f} s)",
                   it, rms(before), rms(after), unit(), ps, lambda, _history.size(),
                   _s.max_runs, seconds_since(_start));
  };
  calibration::LeastSquaresResult r
      = calibration::bounded_levenberg_marquardt(model, x0, lo, hi, o);
  if (_interrupted)
  {
    r.status = "interrupted";
    r.reason = io::signal_name(_interrupted - 128);
  }
  return r;
}

calibration::FitStatistics
Calibration::statistics(const calibration::LeastSquaresResult& r) const
{
  calibration::FitData f;
  f.value = to_p(r.x);
  for (std::size_t i = 0; i < n(); ++i)
  {
    const io::CalibrationParameter& p = _s.parameters[i];
    f.lower.push_back(p.lower), f.upper.push_back(p.upper);
    // Without a typical magnitude, a value at exactly 0 (a bound of 0, say)
    // is judged on 10 % of the start's (demos/studies/README.md).
    f.typical.push_back(p.typical > 0 ? p.typical : (f.value[i] == 0 ? std::abs(p.start) : 0.0));
  }
  f.cost = r.cost;
  f.points = m();
  f.sigma = _s.sigma;
  f.confidence = _s.confidence;
  f.resolution = resolution();
  f.unit = unit();
  if (!(r.has_jacobian and r.residual.ok))
    return calibration::fit_statistics(Eigen::MatrixXd(), f); // no Jacobian: NaN statistics
  // In physical units: ∂r/∂p = ∂r/∂x / scale.
  Eigen::MatrixXd J = r.jacobian;
  for (std::size_t i = 0; i < n(); ++i)
    J.col(i) /= _s.parameters[i].scale;
  return calibration::fit_statistics(J, f);
}
void Calibration::write(const calibration::LeastSquaresResult& r,
                        const calibration::FitStatistics& st)
{
  const std::vector<double> p_fit = to_p(r.x);
  std::vector<std::string> keys;
  for (auto& p : _s.parameters)
    keys.push_back(p.key);
  {
    std::vector<std::string> columns = {"run", "iteration", "purpose"};
    columns.insert(columns.end(), keys.begin(), keys.end());
    for (const char* c : {"cost", "rms", "status", "exit_code", "wall_time", "folder"})
      columns.push_back(c);
    io::CsvTable t(_comm, _results->staged("calibration.csv"), columns);
    for (std::size_t e = 0; e < _history.size(); ++e)
    {
      const Run& run = _history[e];
      auto row = t.row();
      row.set("run", double(e + 1)).set("iteration", run.iteration).set_text("purpose", run.purpose);
      for (std::size_t i = 0; i < n(); ++i)
        row.set(keys[i], run.p[i]);
      row.set("cost", run.cost).set("rms", run.ok() ? rms(run.cost) : nan);
      row.set_text("status", run.ok() ? "completed" : "failed").set("exit_code", run.code);
      row.set("wall_time", run.wall).set_text("folder", fmt::format("runs/run_{:03d}", e + 1));
      t.write(row);
    }
  }
  {
    io::CsvTable t(_comm, _results->staged("fit.csv"),
                   {"t", "measured", "weight", "start", "fitted", "residual"});
    const std::vector<double>& y0 = _history.front().y;
    const std::vector<double>& yf = _history[r.residual.id].y;
    for (std::size_t k = 0; k < m(); ++k)
    {
      const double y = r.residual.ok ? yf[k] : nan;
      t.write(t.row().set("t", _s.t[k]).set("measured", _s.d[k]).set("weight", _s.w[k])
                  .set("start", y0.empty() ? nan : y0[k]).set("fitted", y)
                  .set("residual", y - _s.d[k]));
    }
  }
  if (r.has_jacobian)
  {
    std::vector<std::string> columns = {"t"};
    for (auto& k : keys)
      columns.push_back("d_model_d_" + k);
    io::CsvTable t(_comm, _results->staged("jacobian.csv"), columns);
    for (std::size_t k = 0; k < m(); ++k)
    {
      auto row = t.row().set("t", _s.t[k]);
      for (std::size_t i = 0; i < n(); ++i)
        row.set(columns[i + 1],
                r.jacobian(k, i) / _s.parameters[i].scale / std::sqrt(_s.w[k]));
      t.write(row);
    }
  }
  io::Summary sum;
  sum.set("calibration", _s.name).set("scene", fs::absolute(_s.scene).string());
  sum.set("data", fs::absolute(_s.data_file).string()).set("quantity", _s.quantity);
  sum.set("status", r.status).set("reason", r.reason);
  sum.set("runs", std::int64_t(_history.size())).set("iterations", r.iterations);
  sum.set("points", std::int64_t(m()));
  sum.set("rms_start", std::isfinite(r.cost_start) ? rms(r.cost_start) : nan);
  sum.set("rms_final", r.residual.ok ? rms(r.cost) : nan);
  sum.set("sigma", st.sigma).set("sigma_source", _s.sigma > 0 ? "data.sigma" : "residual");
  sum.set("confidence", _s.confidence).set("resolution", resolution());
  sum.set("condition_number", st.condition).set("wall_time", seconds_since(_start));
  toml::table parameters; // keyed by the dotted scene key, one key each
  for (std::size_t i = 0; i < n(); ++i)
  {
    const auto& p = _s.parameters[i];
    toml::table t;
    t.insert("start", p.start);
    t.insert("value", p_fit[i]);
    t.insert("lower", p.lower);
    t.insert("upper", p.upper);
    if (p.typical > 0)
      t.insert("typical", p.typical);
    t.insert("standard_error", st.standard_error[i]);
    t.insert("ci_lower", st.ci_lower[i]);
    t.insert("ci_upper", st.ci_upper[i]);
    t.insert("curve_change_10_percent", st.change_10_percent[i]);
    t.insert("at_bound", p_fit[i] <= p.lower or p_fit[i] >= p.upper);
    t.insert("poorly_determined", !st.poorly_determined[i].empty());
    if (!st.poorly_determined[i].empty())
      t.insert("why", st.poorly_determined[i]);
    toml::array corr;
    for (double c : st.correlation[i])
      corr.push_back(c);
    t.insert("correlation", corr);
    parameters.insert(p.key, std::move(t));
  }
  sum.set("parameters", std::move(parameters));
  sum.write(_comm, _results->staged("summary.toml"), {"liquepipe calibrate summary (SI units)"});
  io::write_text(_comm, _results->staged("fitted.toml"),
                 "# " + _s.scene.filename().string() + " with the values fitted by liquepipe "
                     + "calibrate " + _s.file.filename().string() + " (" + r.status + ")\n"
                     + io::calibration_scene_text(_base, _s, p_fit, false));
  _results->commit();
}

int Calibration::report(const calibration::LeastSquaresResult& r,
                        const calibration::FitStatistics& st)
{
  auto log = logger();
  const std::vector<double> p_fit = to_p(r.x);
  log->info("calibration '{}': {} ({}) after {} runs, {} iterations, {:.1f} s; rms misfit "
            "{:.6g} -> {:.6g} {}",
            _s.name, r.status, r.reason, _history.size(), r.iterations, seconds_since(_start),
            std::isfinite(r.cost_start) ? rms(r.cost_start) : nan,
            r.residual.ok ? rms(r.cost) : nan, unit());
  for (std::size_t i = 0; i < n(); ++i)
  {
    const auto& p = _s.parameters[i];
    log->info("  {} = {:.6g} +- {:.3g} ({:g} % CI [{:.6g}, {:.6g}]; start {:g}); a 10 % "
              "change (the others refitted) moves the curve by {:.3g} {} rms",
              p.key, p_fit[i], st.quantile * st.standard_error[i], 100 * _s.confidence,
              st.ci_lower[i], st.ci_upper[i], p.start, st.change_10_percent[i], unit());
    if (p_fit[i] <= p.lower or p_fit[i] >= p.upper)
      log->warn("{} ended at its bound {:g}: the best fit may lie beyond it (the statistics "
                "treat it as free)",
                p.key, p_fit[i]);
    if (!st.poorly_determined[i].empty())
      log->warn("{} is poorly determined by this curve: {}", p.key, st.poorly_determined[i]);
    for (std::size_t j = i + 1; j < n(); ++j)
      if (std::abs(st.correlation[i][j]) > 0.99)
        log->warn("{} and {} are correlated ({:.4f}): the curve fixes a combination of them "
                  "better than either",
                  p.key, _s.parameters[j].key, st.correlation[i][j]);
  }
  if (_options.resume)
  {
    MPI_Allreduce(MPI_IN_PLACE, &_reused, 1, MPI_INT, MPI_SUM, _comm);
    log->info("--resume: {} of the {} runs read from the earlier calibration's runs/", _reused,
              _history.size());
  }
  log->info("results in {}: summary.toml, fitted.toml (the scene with the fitted values), "
            "fit.csv, jacobian.csv, calibration.csv (every run)",
            _dir.string());
  if (_options.plots)
    io::run_plot(_comm, "calibration", _dir, _options.quiet());
  if (r.status == "interrupted")
    return _interrupted ? _interrupted : 130;
  return r.status == "failed" ? 2 : r.status == "max_runs" ? 3 : 0;
}
} // namespace

int calibrate(MPI_Comm comm, const CommonOptions& options, int group_size)
{
  io::catch_interrupts();
  Calibration c(comm, options, group_size); // read and check everything before the first run
  c.check_scenes();
  c.open_results();
  const calibration::LeastSquaresResult r = c.fit();
  const calibration::FitStatistics st = c.statistics(r);
  c.write(r, st);
  return c.report(r, st);
}

} // namespace liquepipe::app
