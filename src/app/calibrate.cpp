// liquepipe calibrate: fit scene parameters (η0, A_η, ...) to a measured
// curve w(t) or F(t) by bounded Levenberg–Marquardt least squares with
// finite-difference Jacobians, the runs of one Jacobian (or of several
// damping trials) spread over groups of MPI ranks.
//
// The misfit is S(p) = 1/2 Σ_k w_k (y(t_k; p) − d_k)², y being a pipe.csv
// column of `liquepipe run` linearly interpolated to the data times t_k.
// At the fit the Jacobian J = ∂r/∂p gives the usual linearised covariance
// C = σ² (JᵀJ)⁻¹ (σ² from data.sigma, else S·2/(m − n)) and Student-t
// confidence intervals. Identifiability does not rest on the noise alone: a
// parameter is reported as poorly determined when a 10 % change of it, the
// other parameters refitted (linearised), moves the curve by less than the
// data's resolution, or when its confidence interval is wider than ±50 %.
#include "cases.h"
#include "../calibration/Statistics.h"
#include "commands.h"

#include "../io/Results.h"
#include "../io/RunScene.h"
#include "../io/Scene.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

namespace liquepipe::app
{

namespace
{
namespace fs = std::filesystem;
constexpr double nan = std::numeric_limits<double>::quiet_NaN();
constexpr double inf = std::numeric_limits<double>::infinity();

using cases::refuse;

/// One parameter to fit: a dotted scene key with a start and bounds.
struct Parameter
{
  std::string key;
  double start = 0, lower = 0, upper = 0;
  double scale = 1; ///< p = scale · x: the fit works on x ~ 1
  std::string short_name() const { return key.substr(key.rfind('.') + 1); }
};

struct CalibrationSpec
{
  fs::path file;
  std::string name;
  fs::path scene;
  std::vector<Parameter> parameters;
  toml::table file_table; ///< the calibration file (owns the [set] values)
  // [data]
  fs::path data_file;
  std::string time_column = "t", value_column, weight_column, quantity;
  double scale = 1;                 ///< data value · scale = the quantity in SI
  double sigma = 0;                 ///< measurement standard deviation (0: estimate)
  double resolution = 1e-3;         ///< relative to the data's range
  double window[2] = {-inf, inf};
  // [calibration]
  int max_runs = 60;
  /// relative finite-difference step: 1e-2, not 1e-3: the runs carry numerical noise
  /// (adaptive steps, Newton tolerances) that 1e-3 turned into a Jacobian too wrong in
  /// the poorly determined direction (pipe 3 from 20 s: 95 % CIs that missed the truth)
  double difference_step = 1e-2;
  double tolerance = 1e-3;         ///< relative parameter step at convergence
  double confidence = 0.95;
  double damping = 1e-2;           ///< initial Marquardt λ
  // the data, SI, inside the window
  std::vector<double> t, d, w;
};

/// pipe.csv columns a curve can be compared with (the others are bookkeeping).
const std::vector<std::string>& curve_quantities()
{
  static const std::vector<std::string> q
      = {"w_x", "w_y", "v_x", "v_y", "F_fluid_x", "F_fluid_y", "F_struct_x", "F_struct_y",
         "F_drag", "p_eff_pipe", "tau_y_pipe", "eta_pipe", "u_e_pipe_top", "travel"};
  return q;
}

/// SI unit of a curve quantity (for messages).
std::string unit_of(const std::string& q)
{
  if (q == "w_x" or q == "w_y" or q == "travel")
    return "m";
  if (q == "v_x" or q == "v_y")
    return "m/s";
  if (q.rfind("F_", 0) == 0)
    return "N/m";
  if (q == "eta_pipe")
    return "Pa s";
  return "Pa";
}

/// A TOML basic string's content (quotes, backslashes, control characters escaped).
std::string toml_escape(const std::string& text)
{
  std::string out;
  for (char c : text)
  {
    if (c == '"' or c == '\\')
      out += '\\', out += c;
    else if (c == '\n')
      out += "\\n";
    else if (static_cast<unsigned char>(c) < 0x20)
      out += ' ';
    else
      out += c;
  }
  return out;
}

std::string join(const std::vector<std::string>& v)
{
  std::string s;
  for (auto& x : v)
    s += (s.empty() ? "" : ", ") + x;
  return s;
}

std::vector<std::string> split_csv_line(const std::string& line)
{
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ','))
  {
    while (!cell.empty() and (cell.back() == '\r' or cell.back() == ' '))
      cell.pop_back();
    while (!cell.empty() and cell.front() == ' ')
      cell.erase(cell.begin());
    if (cell.size() >= 2 and cell.front() == '"' and cell.back() == '"')
      cell = cell.substr(1, cell.size() - 2);
    out.push_back(cell);
  }
  if (!line.empty() and line.back() == ',')
    out.push_back("");
  return out;
}

/// A CSV table: its header and numeric rows ('#' lines skipped).
struct Table
{
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::vector<int> lines; ///< file line of each row
  int column(const std::string& name) const
  {
    auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1 : int(it - header.begin());
  }
};

Table read_table(const fs::path& file, const fs::path& spec_file, const std::string& key)
{
  std::ifstream in(file);
  if (!in)
    refuse(spec_file, key, "cannot read '" + file.string() + "'");
  Table t;
  std::string line;
  int n = 0;
  while (std::getline(in, line))
  {
    ++n;
    if (line.empty() or line[0] == '#' or line == "\r")
      continue;
    auto cells = split_csv_line(line);
    if (t.header.empty())
    {
      t.header = cells;
      continue;
    }
    std::vector<double> row(cells.size(), nan);
    for (std::size_t c = 0; c < cells.size(); ++c)
    {
      try
      {
        std::size_t used = 0;
        row[c] = std::stod(cells[c], &used);
        if (used != cells[c].size())
          row[c] = nan;
      }
      catch (const std::exception&)
      {
      }
    }
    t.rows.push_back(row);
    t.lines.push_back(n);
  }
  if (t.header.empty())
    refuse(spec_file, key, "'" + file.string() + "' is empty (a CSV with a header line)");
  return t;
}

double number(const toml::table& t, const std::string& key, const fs::path& file,
              const std::string& where, double fallback, double lo, double hi,
              const std::string& range)
{
  const toml::node* n = t.get(key);
  if (!n)
    return fallback;
  auto v = n->value<double>();
  if (!v or n->is_boolean())
    refuse(file, where, "must be a number");
  if (!(std::isfinite(*v) and *v >= lo and *v <= hi))
    refuse(file, where, fmt::format("{:g} is out of range ({})", *v, range));
  return *v;
}

std::string string_key(const toml::table& t, const std::string& key, const fs::path& file,
                       const std::string& where, const std::string& fallback)
{
  const toml::node* n = t.get(key);
  if (!n)
    return fallback;
  if (!n->is_string())
    refuse(file, where, "must be a string (a column name)");
  return n->as_string()->get();
}

void allow_only(const toml::table& t, const fs::path& file, const std::string& table,
                const std::vector<std::string>& allowed)
{
  for (auto&& [k, v] : t)
    if (std::find(allowed.begin(), allowed.end(), std::string(k.str())) == allowed.end())
      refuse(file, table + "." + std::string(k.str()), "unknown (allowed: " + join(allowed) + ")");
}

CalibrationSpec read_calibration(const fs::path& file)
{
  CalibrationSpec s;
  s.file = file;
  s.file_table = cases::read_toml(file);
  const toml::table& t = s.file_table;
  allow_only(t, file, "", {"calibration", "data", "parameters", "set"});
  const toml::table* ct = t["calibration"].as_table();
  if (!ct)
    refuse(file, "calibration", "missing: [calibration] with the base scene");
  allow_only(*ct, file, "calibration",
             {"name", "scene", "max_runs", "difference_step", "tolerance", "confidence",
              "damping"});
  s.name = string_key(*ct, "name", file, "calibration.name", file.stem().string());
  const std::string scene = string_key(*ct, "scene", file, "calibration.scene", "");
  if (scene.empty())
    refuse(file, "calibration.scene", "missing: the base scene of `liquepipe run` (relative to "
                                   "this file)");
  s.scene = cases::relative_to(file, scene);
  if (!fs::is_regular_file(s.scene))
    refuse(file, "calibration.scene", "'" + s.scene.string() + "' is not a readable file");
  s.max_runs = int(number(*ct, "max_runs", file, "calibration.max_runs", 60, 1, 10000,
                          "1 ... 10000 runs of the scene"));
  s.difference_step = number(*ct, "difference_step", file, "calibration.difference_step",
                             1e-2, 1e-8, 0.2, "1e-8 ... 0.2, relative to the parameter");
  s.tolerance = number(*ct, "tolerance", file, "calibration.tolerance", 1e-3, 1e-10, 0.1,
                       "1e-10 ... 0.1, relative parameter step at convergence");
  s.confidence = number(*ct, "confidence", file, "calibration.confidence", 0.95, 0.5,
                        0.9999, "0.5 ... 0.9999");
  s.damping = number(*ct, "damping", file, "calibration.damping", 1e-2, 1e-12, 1e6,
                     "1e-12 ... 1e6");

  // [data]
  const toml::table* dt = t["data"].as_table();
  if (!dt)
    refuse(file, "data", "missing: [data] with file, value (its column) and quantity");
  allow_only(*dt, file, "data",
             {"file", "time", "value", "quantity", "scale", "weight", "sigma", "window",
              "resolution"});
  const std::string data = string_key(*dt, "file", file, "data.file", "");
  if (data.empty())
    refuse(file, "data.file", "missing: the measured curve, a CSV file with a header line");
  s.data_file = cases::relative_to(file, data);
  s.time_column = string_key(*dt, "time", file, "data.time", "t");
  s.value_column = string_key(*dt, "value", file, "data.value", "");
  if (s.value_column.empty())
    refuse(file, "data.value", "missing: the name of the CSV column with the measured values");
  s.weight_column = string_key(*dt, "weight", file, "data.weight", "");
  s.quantity = string_key(*dt, "quantity", file, "data.quantity", "");
  const auto& q = curve_quantities();
  if (std::find(q.begin(), q.end(), s.quantity) == q.end())
    refuse(file, "data.quantity",
        "'" + s.quantity + "' is not a pipe.csv column of `liquepipe run` the curve can be "
                           "compared with (allowed: " + join(q) + ")");
  s.scale = number(*dt, "scale", file, "data.scale", 1.0, -1e12, 1e12,
                   "a non-zero number: data value x scale = the quantity in SI units");
  if (s.scale == 0)
    refuse(file, "data.scale", "0 is out of range (non-zero)");
  s.sigma = number(*dt, "sigma", file, "data.sigma", 0.0, 1e-300, 1e300,
                   "> 0, the measurement standard deviation in SI units of the quantity");
  s.resolution = number(*dt, "resolution", file, "data.resolution", 1e-3, 0, 0.5,
                        "0 ... 0.5 of the data's range");
  if (const toml::node* wn = dt->get("window"))
  {
    const toml::array* a = wn->as_array();
    if (!a or a->size() != 2 or !(*a)[0].value<double>() or !(*a)[1].value<double>())
      refuse(file, "data.window", "must be [t_start, t_end] in seconds");
    s.window[0] = *(*a)[0].value<double>();
    s.window[1] = *(*a)[1].value<double>();
    if (!(s.window[0] < s.window[1]))
      refuse(file, "data.window", fmt::format("[{:g}, {:g}]: t_start must be below t_end",
                                           s.window[0], s.window[1]));
  }

  // [set]: fixed changes to the base scene (e.g. consolidation.start_time).
  if (const toml::node* st = t.get("set"))
  {
    if (!st->is_table())
      refuse(file, "set", "must be a table of \"table.key\" = value");
    for (auto&& [k, v] : *st->as_table())
    {
      const std::string key(k.str());
      cases::require_dotted(file, "set.\"" + key + "\"", key, "consolidation.start_time");
      if (v.is_table())
        refuse(file, "set.\"" + key + "\"", "must be a value (number, string, boolean, list)");
    }
  }

  // [parameters]
  const toml::table* pt = t["parameters"].as_table();
  if (!pt or pt->empty())
    refuse(file, "parameters", "missing or empty: [parameters] with \"table.key\" = "
                            "{ start = ..., lower = ..., upper = ... }");
  for (auto&& [k, v] : *pt)
  {
    Parameter p;
    p.key = std::string(k.str());
    const std::string where = "parameters.\"" + p.key + "\"";
    cases::require_dotted(file, where, p.key, "rheology.viscosity_gain");
    const toml::table* r = v.as_table();
    if (!r)
      refuse(file, where, "must be a table { start = ..., lower = ..., upper = ... }");
    allow_only(*r, file, where, {"start", "lower", "upper"});
    for (const char* c : {"start", "lower", "upper"})
      if (!r->get(c))
        refuse(file, where + "." + c, "missing (a number; every parameter needs start, lower "
                                   "and upper)");
    p.start = number(*r, "start", file, where + ".start", 0, -1e300, 1e300, "finite");
    p.lower = number(*r, "lower", file, where + ".lower", 0, -1e300, 1e300, "finite");
    p.upper = number(*r, "upper", file, where + ".upper", 0, -1e300, 1e300, "finite");
    if (!(p.lower < p.upper))
      refuse(file, where, fmt::format("lower = {:g} must be below upper = {:g}", p.lower, p.upper));
    if (p.start < p.lower or p.start > p.upper)
      refuse(file, where + ".start",
          fmt::format("{:g} is outside the bounds [{:g}, {:g}]", p.start, p.lower, p.upper));
    p.scale = p.start != 0 ? std::abs(p.start) : 0.1 * (p.upper - p.lower);
    for (auto& o : s.parameters)
      if (o.key == p.key)
        refuse(file, where, "listed twice");
    s.parameters.push_back(p);
  }
  if (s.parameters.size() > 20)
    refuse(file, "parameters", fmt::format("{} parameters; at most 20", s.parameters.size()));

  // The measured curve.
  const Table data_table = read_table(s.data_file, file, "data.file");
  const int ct_col = data_table.column(s.time_column);
  const int cv_col = data_table.column(s.value_column);
  const int cw_col = s.weight_column.empty() ? -1 : data_table.column(s.weight_column);
  const std::string columns = "'" + s.data_file.string() + "' has the columns " + join(data_table.header);
  if (ct_col < 0)
    refuse(file, "data.time", "no column '" + s.time_column + "': " + columns);
  if (cv_col < 0)
    refuse(file, "data.value", "no column '" + s.value_column + "': " + columns);
  if (!s.weight_column.empty() and cw_col < 0)
    refuse(file, "data.weight", "no column '" + s.weight_column + "': " + columns);
  double previous = -inf;
  for (std::size_t i = 0; i < data_table.rows.size(); ++i)
  {
    const auto& row = data_table.rows[i];
    const int line = data_table.lines[i];
    auto cell = [&](int c, const std::string& key, const std::string& column)
    {
      const double x = c < int(row.size()) ? row[c] : nan;
      if (!std::isfinite(x))
        refuse(file, key, fmt::format("'{}' line {}: column '{}' is not a finite number",
                                   s.data_file.string(), line, column));
      return x;
    };
    const double ti = cell(ct_col, "data.time", s.time_column);
    const double di = cell(cv_col, "data.value", s.value_column);
    const double wi = cw_col >= 0 ? cell(cw_col, "data.weight", s.weight_column) : 1.0;
    if (!(ti > previous))
      refuse(file, "data.time", fmt::format("'{}' line {}: time {:g} s is not after the previous "
                                         "{:g} s (times must increase strictly)",
                                         s.data_file.string(), line, ti, previous));
    previous = ti;
    if (wi < 0)
      refuse(file, "data.weight", fmt::format("'{}' line {}: weight {:g} < 0",
                                           s.data_file.string(), line, wi));
    if (ti < s.window[0] or ti > s.window[1] or wi == 0)
      continue;
    s.t.push_back(ti);
    s.d.push_back(di * s.scale);
    s.w.push_back(wi);
  }
  if (s.t.size() < s.parameters.size() + 1)
    refuse(file, "data", fmt::format("{} data point(s) with non-zero weight in the window; "
                                  "fitting {} parameter(s) needs at least {}",
                                  s.t.size(), s.parameters.size(), s.parameters.size() + 1));
  if (s.t.front() < 0)
    refuse(file, "data.time", fmt::format("time {:g} s < 0 (the run starts at t = 0)",
                                       s.t.front()));
  // Weights normalised to mean 1, so that rms values are in the quantity's units.
  const double wmean = std::accumulate(s.w.begin(), s.w.end(), 0.0) / double(s.w.size());
  for (auto& x : s.w)
    x /= wmean;
  return s;
}

/// The scene with parameters p, for the calibration's runs: no fields or
/// checkpoints (only pipe.csv is compared), to end at the last data time.
std::string scene_text(const toml::table& base, const CalibrationSpec& s,
                       const std::vector<double>& p, bool for_runs)
{
  toml::table t = base;
  for (std::size_t i = 0; i < p.size(); ++i)
    cases::set_key(t, s.parameters[i].key, toml::value<double>(p[i]));
  if (for_runs)
  {
    cases::set_key(t, "output.xdmf", toml::value<bool>(false));
    cases::set_key(t, "output.checkpoints", toml::value<bool>(false));
  }
  std::ostringstream out;
  out << t << "\n";
  return out.str();
}

// ---- small dense linear algebra (n <= 20) ----
using Matrix = std::vector<std::vector<double>>;

/// Solve A x = b by Gaussian elimination with partial pivoting; false if singular.
bool solve(Matrix A, std::vector<double> b, std::vector<double>& x)
{
  const std::size_t n = b.size();
  for (std::size_t k = 0; k < n; ++k)
  {
    std::size_t piv = k;
    for (std::size_t i = k + 1; i < n; ++i)
      if (std::abs(A[i][k]) > std::abs(A[piv][k]))
        piv = i;
    if (!(std::abs(A[piv][k]) > 0))
      return false;
    std::swap(A[k], A[piv]);
    std::swap(b[k], b[piv]);
    for (std::size_t i = k + 1; i < n; ++i)
    {
      const double f = A[i][k] / A[k][k];
      for (std::size_t j = k; j < n; ++j)
        A[i][j] -= f * A[k][j];
      b[i] -= f * b[k];
    }
  }
  x.assign(n, 0.0);
  for (std::size_t k = n; k-- > 0;)
  {
    double r = b[k];
    for (std::size_t j = k + 1; j < n; ++j)
      r -= A[k][j] * x[j];
    x[k] = r / A[k][k];
  }
  return true;
}

/// Eigen-decomposition of a symmetric matrix (cyclic Jacobi): A = V diag(l) Vᵀ.
void symmetric_eigen(Matrix A, std::vector<double>& l, Matrix& V)
{
  const std::size_t n = A.size();
  V.assign(n, std::vector<double>(n, 0.0));
  for (std::size_t i = 0; i < n; ++i)
    V[i][i] = 1;
  for (int sweep = 0; sweep < 100; ++sweep)
  {
    double off = 0, diag = 0;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        (i == j ? diag : off) += A[i][j] * A[i][j];
    if (off <= 1e-30 * diag)
      break;
    for (std::size_t p = 0; p < n; ++p)
      for (std::size_t q = p + 1; q < n; ++q)
      {
        if (A[p][q] == 0)
          continue;
        const double theta = (A[q][q] - A[p][p]) / (2 * A[p][q]);
        const double t = (theta >= 0 ? 1 : -1) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), sn = t * c;
        for (std::size_t k = 0; k < n; ++k)
        {
          const double akp = A[k][p], akq = A[k][q];
          A[k][p] = c * akp - sn * akq;
          A[k][q] = sn * akp + c * akq;
        }
        for (std::size_t k = 0; k < n; ++k)
        {
          const double apk = A[p][k], aqk = A[q][k];
          A[p][k] = c * apk - sn * aqk;
          A[q][k] = sn * apk + c * aqk;
        }
        for (std::size_t k = 0; k < n; ++k)
        {
          const double vkp = V[k][p], vkq = V[k][q];
          V[k][p] = c * vkp - sn * vkq;
          V[k][q] = sn * vkp + c * vkq;
        }
      }
  }
  l.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    l[i] = A[i][i];
}

/// One evaluation of the model (one `liquepipe run`).
struct Evaluation
{
  std::vector<double> p;      ///< parameter values
  std::vector<double> y;      ///< the model at the data times
  std::string purpose;        ///< start, jacobian, trial
  int iteration = 0;
  int code = 0;
  double wall = 0;
  double cost = inf;
  std::string error;
  bool ok() const { return code == 0 and std::isfinite(cost); }
};

/// The model curve of a finished run at the data times (nan where the run
/// does not reach a data time).
std::vector<double> model_curve(const fs::path& pipe_csv, const CalibrationSpec& s,
                                std::string& problem)
{
  std::vector<double> y(s.t.size(), nan);
  std::ifstream in(pipe_csv);
  std::string line;
  if (!std::getline(in, line))
  {
    problem = pipe_csv.string() + " is missing";
    return y;
  }
  const auto header = split_csv_line(line);
  const auto ti = std::find(header.begin(), header.end(), "t") - header.begin();
  const auto qi = std::find(header.begin(), header.end(), s.quantity) - header.begin();
  if (ti == std::ptrdiff_t(header.size()) or qi == std::ptrdiff_t(header.size()))
  {
    problem = pipe_csv.string() + " has no column " + s.quantity;
    return y;
  }
  // The run starts at rest at t = 0: w = 0, v = 0 there; other quantities
  // are extrapolated flat from the first step.
  std::vector<double> T, Q;
  int number = 1;
  while (std::getline(in, line))
  {
    ++number;
    const auto c = split_csv_line(line);
    if (c.size() != header.size())
      continue;
    // strtod, not stod: a bad cell (or a subnormal) must fail this run only,
    // on its group leader, not throw past the collectives of the batch.
    char* end = nullptr;
    const double tv = std::strtod(c[ti].c_str(), &end);
    const bool t_ok = end != c[ti].c_str() and *end == '\0';
    const double qv = std::strtod(c[qi].c_str(), &end);
    const bool q_ok = end != c[qi].c_str() and *end == '\0';
    if (!t_ok or !q_ok or !std::isfinite(tv))
    {
      problem = fmt::format("{} line {}: column {} is not a number", pipe_csv.string(), number,
                            t_ok ? s.quantity : std::string("t"));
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
  const bool zero_at_start = s.quantity == "w_x" or s.quantity == "w_y" or s.quantity == "travel";
  for (std::size_t k = 0; k < s.t.size(); ++k)
  {
    const double tk = s.t[k];
    if (tk > T.back() * (1 + 1e-12) + 1e-12)
      continue;
    auto it = std::lower_bound(T.begin(), T.end(), tk);
    if (it == T.begin())
    {
      y[k] = zero_at_start and tk < T[0] ? Q[0] * tk / T[0] : Q[0];
      continue;
    }
    if (it == T.end())
    {
      y[k] = Q.back();
      continue;
    }
    const std::size_t j = it - T.begin();
    const double f = (tk - T[j - 1]) / (T[j] - T[j - 1]);
    y[k] = Q[j - 1] + f * (Q[j] - Q[j - 1]);
  }
  if (!std::isfinite(y.back()))
    problem = fmt::format("the run ended at t = {:g} s, before the last data time {:g} s",
                          T.back(), s.t.back());
  return y;
}

double cost_of(const CalibrationSpec& s, const std::vector<double>& y)
{
  double c = 0;
  for (std::size_t k = 0; k < y.size(); ++k)
  {
    const double r = y[k] - s.d[k];
    c += 0.5 * s.w[k] * r * r;
  }
  return std::isfinite(c) ? c : inf;
}

} // namespace

int calibrate(MPI_Comm comm, const CommonOptions& options, int group_size)
{
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  auto seconds_since = [](clock::time_point t)
  { return std::chrono::duration<double>(clock::now() - t).count(); };
  auto log = io::logger();
  int rank;
  MPI_Comm_rank(comm, &rank);
  cases::Groups g(comm, group_size);
  io::catch_interrupts();

  // Read and check everything before the first run.
  const CalibrationSpec s = read_calibration(options.scene_file);
  const fs::path& file = options.scene_file;
  toml::table base = cases::read_toml(s.scene);
  if (const toml::table* st = s.file_table["set"].as_table())
    for (auto&& [k, v] : *st)
    {
      for (auto& p : s.parameters)
        if (p.key == std::string(k.str()))
          refuse(file, "set.\"" + p.key + "\"", "is also a parameter to fit");
      try
      {
        cases::set_key(base, std::string(k.str()), v);
      }
      catch (const std::exception& e)
      {
        refuse(file, "set.\"" + std::string(k.str()) + "\"", e.what());
      }
    }
  const std::size_t n = s.parameters.size(), m = s.t.size();
  std::vector<double> start(n), lower(n), upper(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    start[i] = s.parameters[i].start;
    lower[i] = s.parameters[i].lower;
    upper[i] = s.parameters[i].upper;
  }
  // The scene at the start and at each bound must be one `run` accepts.
  for (int corner = -1; corner < int(n) * 2; ++corner)
  {
    std::vector<double> p = start;
    std::string which = "start";
    if (corner >= 0)
    {
      const std::size_t i = corner / 2;
      p[i] = corner % 2 ? upper[i] : lower[i];
      which = fmt::format("parameters.\"{}\".{}", s.parameters[i].key,
                          corner % 2 ? "upper" : "lower");
    }
    try
    {
      cases::check_scene("run", scene_text(base, s, p, true), s.scene.string());
    }
    catch (const std::exception& e)
    {
      if (corner < 0)
        throw std::runtime_error(fmt::format(
            "{}: the base scene with the start values is refused: {}", file.string(), e.what()));
      refuse(file, which, fmt::format("{:g}: the scene refuses it: {}", p[corner / 2], e.what()));
    }
  }
  {
    io::Scene scene = io::Scene::from_string(scene_text(base, s, start, true), s.scene.string());
    const double end_time = io::read_run(scene).interaction.end_time;
    if (s.t.back() > end_time * (1 + 1e-12))
      refuse(file, "data", fmt::format("the last data time {:g} s is after the scene's "
                                    "time.end_time = {:g} s ({}): set data.window or raise "
                                    "time.end_time",
                                    s.t.back(), end_time, s.scene.string()));
  }

  const fs::path dir = options.out_dir ? *options.out_dir : fs::path("results") / s.name;
  io::ResultsDirectory results(comm, dir);
  const fs::path runs_dir = dir / "runs";
  // The runs of an earlier calibration into DIR are replaced, or with
  // --resume reused where their scene is the same text (the method is
  // deterministic for a given number of rank groups: an interrupted
  // calibration, or one continued with a larger max_runs, retraces its path).
  if (rank == 0)
  {
    if (!options.resume)
      fs::remove_all(runs_dir);
    fs::create_directories(runs_dir);
  }
  int reused = 0;
  MPI_Barrier(comm);

  double dmin = *std::min_element(s.d.begin(), s.d.end());
  double dmax = *std::max_element(s.d.begin(), s.d.end());
  const double resolution = s.resolution * (dmax - dmin);
  {
    std::string ps;
    for (auto& p : s.parameters)
      ps += fmt::format("\n  {} = {:g} in [{:g}, {:g}]", p.key, p.start, p.lower, p.upper);
    log->info("liquepipe calibrate '{}': scene {}, {} data points of {} from {} (t in "
              "[{:g}, {:g}] s); parameters:{}",
              s.name, s.scene.string(), m, s.quantity, s.data_file.string(),
              s.t.front(), s.t.back(), ps);
    log->info("method: bounded Levenberg-Marquardt, forward differences (step {:g}), "
              "tolerance {:g}, at most {} runs, on {} group(s) of {} rank(s); sigma: {}; "
              "output to {}",
              s.difference_step, s.tolerance, s.max_runs, g.count, g.size,
              s.sigma > 0 ? fmt::format("{:g} (data.sigma)", s.sigma)
                          : std::string("estimated from the residual"),
              dir.string());
  }

  // ---- evaluations: a batch of parameter vectors over the rank groups ----
  std::vector<Evaluation> history;
  int interrupted = 0;
  auto evaluate = [&](std::vector<Evaluation> batch) -> std::vector<Evaluation>
  {
    const std::size_t first = history.size();
    std::vector<double> y(batch.size() * m, 0.0), codes(batch.size(), 0.0),
        walls(batch.size(), 0.0);
    std::vector<std::string> errors(batch.size());
    for (std::size_t b = 0; b < batch.size(); ++b)
    {
      if (int(b % g.count) != g.index)
        continue;
      const std::size_t id = first + b + 1;
      const fs::path input = runs_dir / fmt::format("run_{:03d}.toml", id);
      const fs::path out = runs_dir / fmt::format("run_{:03d}", id);
      const std::string text = scene_text(base, s, batch[b].p, true);
      // A signal stops the batch before its next run (collective in the group).
      if (const int sig = io::stop_requested(g.comm))
      {
        if (g.leader)
          codes[b] = 128 + sig, errors[b] = "not run: " + io::signal_name(sig);
        continue;
      }
      // --resume: a completed run of the same scene text is read, not rerun.
      double earlier_wall = -1;
      if (options.resume and g.leader)
      {
        std::ifstream in(input);
        const std::string old((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
        if (in and old == text and fs::exists(out / "pipe.csv"))
          try
          {
            const toml::table sum = toml::parse_file((out / "summary.toml").string());
            if (sum["status"].value_or(std::string()) == "completed")
              earlier_wall = sum["wall_time"].value_or(0.0);
          }
          catch (const std::exception&)
          {
          }
      }
      MPI_Bcast(&earlier_wall, 1, MPI_DOUBLE, 0, g.comm);
      cases::CaseResult r;
      if (earlier_wall >= 0)
      {
        r.wall = earlier_wall;
        reused += g.leader;
      }
      else
        r = cases::run_case(g.comm, "run", text, input, out, options);
      if (!g.leader)
        continue;
      codes[b] = r.code;
      walls[b] = r.wall;
      std::string problem = r.error;
      std::vector<double> yb(m, nan);
      if (r.code == 0)
        yb = model_curve(out / "pipe.csv", s, problem);
      else if (problem.empty())
      {
        // A run that stopped (exit 2/3) says why in its summary.toml.
        try
        {
          const toml::table sum = toml::parse_file((out / "summary.toml").string());
          problem = fmt::format("exit code {}: {}", r.code,
                                sum["failure"].value_or(std::string("see its log")));
        }
        catch (const std::exception&)
        {
          problem = fmt::format("exit code {}", r.code);
        }
      }
      std::copy(yb.begin(), yb.end(), y.begin() + b * m);
      errors[b] = problem;
    }
    MPI_Allreduce(MPI_IN_PLACE, y.data(), int(y.size()), MPI_DOUBLE, MPI_SUM, comm);
    MPI_Allreduce(MPI_IN_PLACE, codes.data(), int(codes.size()), MPI_DOUBLE, MPI_SUM, comm);
    MPI_Allreduce(MPI_IN_PLACE, walls.data(), int(walls.size()), MPI_DOUBLE, MPI_SUM, comm);
    // Group leaders' messages reach rank 0 (for the history and the log).
    for (std::size_t b = 0; b < batch.size(); ++b)
    {
      const int owner = int(b % g.count) * g.size;
      if (owner != 0)
      {
        if (rank == owner)
        {
          int len = int(errors[b].size());
          MPI_Send(&len, 1, MPI_INT, 0, 7, comm);
          MPI_Send(errors[b].data(), len, MPI_CHAR, 0, 8, comm);
        }
        else if (rank == 0)
        {
          int len;
          MPI_Recv(&len, 1, MPI_INT, owner, 7, comm, MPI_STATUS_IGNORE);
          errors[b].resize(len);
          MPI_Recv(errors[b].data(), len, MPI_CHAR, owner, 8, comm, MPI_STATUS_IGNORE);
        }
      }
    }
    for (std::size_t b = 0; b < batch.size(); ++b)
    {
      Evaluation& e = batch[b];
      e.y.assign(y.begin() + b * m, y.begin() + (b + 1) * m);
      e.code = int(codes[b]);
      e.wall = walls[b];
      e.error = errors[b];
      e.cost = e.code == 0 ? cost_of(s, e.y) : inf;
      if (e.code == 130 or e.code == 143)
        interrupted = e.code;
      history.push_back(e);
    }
    if (const int sig = io::stop_requested(comm))
      interrupted = 128 + sig;
    return batch;
  };
  auto runs_left = [&]() { return s.max_runs - int(history.size()); };

  // Scaled variables x = p / scale: the fit works on numbers of order 1.
  std::vector<double> scale(n), xlo(n), xhi(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    scale[i] = s.parameters[i].scale;
    xlo[i] = lower[i] / scale[i];
    xhi[i] = upper[i] / scale[i];
  }
  auto to_p = [&](const std::vector<double>& x)
  {
    std::vector<double> p(n);
    for (std::size_t i = 0; i < n; ++i)
      p[i] = std::clamp(x[i] * scale[i], lower[i], upper[i]);
    return p;
  };
  auto residual = [&](const Evaluation& e)
  {
    std::vector<double> r(m);
    for (std::size_t k = 0; k < m; ++k)
      r[k] = std::sqrt(s.w[k]) * (e.y[k] - s.d[k]);
    return r;
  };

  std::string status = "converged", reason;
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i)
    x[i] = start[i] / scale[i];
  Evaluation current = evaluate({Evaluation{to_p(x), {}, "start", 0}})[0];
  if (!current.ok())
  {
    std::string why = current.error.empty() ? fmt::format("exit code {}", current.code)
                                            : current.error;
    if (rank == 0)
      log->error("the run at the start values failed ({}): see {}", why,
                 (runs_dir / "run_001").string());
    status = interrupted ? "interrupted" : "failed";
    reason = "the run at the start values failed: " + why;
  }
  const double cost_start = current.cost;
  const std::vector<double> y_start = current.y;
  Matrix J(m, std::vector<double>(n, 0.0)); // ∂r/∂x at `current`
  bool have_jacobian = false;
  double lambda = s.damping;
  int iteration = 0;
  auto rms = [&](double cost) { return std::sqrt(2 * cost / double(m)); };
  const std::string unit = unit_of(s.quantity);
  if (current.ok())
    log->info("[calibrate] start: rms misfit {:.6g} {} (run 1 in {:.1f} s)", rms(current.cost),
              unit, current.wall);

  // Jacobian at `current` by forward differences (a step away from a bound).
  auto jacobian = [&]() -> bool
  {
    if (runs_left() < int(n))
    {
      status = "max_runs";
      reason = fmt::format("calibration.max_runs = {} reached", s.max_runs);
      return false;
    }
    std::vector<Evaluation> batch;
    std::vector<double> h(n);
    for (std::size_t i = 0; i < n; ++i)
    {
      std::vector<double> xi = x;
      h[i] = s.difference_step * std::max(std::abs(x[i]), 1.0);
      if (xi[i] + h[i] > xhi[i])
        h[i] = -h[i];
      // The step actually taken (bounds narrower than two steps clip it).
      xi[i] = std::clamp(xi[i] + h[i], xlo[i], xhi[i]);
      h[i] = xi[i] - x[i];
      if (h[i] == 0)
      {
        status = "failed";
        reason = fmt::format("{}: the bounds leave no room for a finite-difference step",
                             s.parameters[i].key);
        return false;
      }
      batch.push_back(Evaluation{to_p(xi), {}, "jacobian", iteration});
    }
    batch = evaluate(batch);
    const auto r0 = residual(current);
    for (std::size_t i = 0; i < n; ++i)
    {
      if (!batch[i].ok())
      {
        status = interrupted ? "interrupted" : "failed";
        reason = fmt::format("the finite-difference run for {} failed ({})",
                             s.parameters[i].key,
                             batch[i].error.empty() ? fmt::format("exit code {}", batch[i].code)
                                                    : batch[i].error);
        return false;
      }
      const auto ri = residual(batch[i]);
      for (std::size_t k = 0; k < m; ++k)
        J[k][i] = (ri[k] - r0[k]) / h[i];
    }
    have_jacobian = true;
    return true;
  };

  while (current.ok() and !interrupted)
  {
    if (!jacobian())
      break;
    if (interrupted)
    {
      status = "interrupted";
      break;
    }
    ++iteration;
    // Gauss–Newton system in x: A = JᵀJ, g = Jᵀr.
    const auto r = residual(current);
    Matrix A(n, std::vector<double>(n, 0.0));
    std::vector<double> gvec(n, 0.0);
    for (std::size_t k = 0; k < m; ++k)
      for (std::size_t i = 0; i < n; ++i)
      {
        gvec[i] += J[k][i] * r[k];
        for (std::size_t j = 0; j < n; ++j)
          A[i][j] += J[k][i] * J[k][j];
      }
    if (current.cost == 0)
    {
      reason = "the curve is matched exactly";
      break;
    }
    // Parameters at a bound with the gradient pushing out stay there.
    std::vector<bool> free(n, true);
    for (std::size_t i = 0; i < n; ++i)
      if ((x[i] <= xlo[i] and gvec[i] > 0) or (x[i] >= xhi[i] and gvec[i] < 0))
        free[i] = false;
    double amax = 0;
    for (std::size_t i = 0; i < n; ++i)
      amax = std::max(amax, A[i][i]);
    bool clamped = false; // the last step() was cut by a bound
    auto step = [&](double lam)
    {
      clamped = false;
      std::vector<std::size_t> idx;
      for (std::size_t i = 0; i < n; ++i)
        if (free[i])
          idx.push_back(i);
      Matrix B(idx.size(), std::vector<double>(idx.size()));
      std::vector<double> rhs(idx.size()), dx;
      for (std::size_t a = 0; a < idx.size(); ++a)
      {
        for (std::size_t b = 0; b < idx.size(); ++b)
          B[a][b] = A[idx[a]][idx[b]];
        B[a][a] += lam * std::max(A[idx[a]][idx[a]], 1e-12 * amax + 1e-300);
        rhs[a] = -gvec[idx[a]];
      }
      std::vector<double> xn = x;
      if (!idx.empty() and solve(B, rhs, dx))
        for (std::size_t a = 0; a < idx.size(); ++a)
        {
          xn[idx[a]] = std::clamp(x[idx[a]] + dx[a], xlo[idx[a]], xhi[idx[a]]);
          clamped = clamped or xn[idx[a]] != x[idx[a]] + dx[a];
        }
      return xn;
    };
    // Converged when even the undamped (Gauss–Newton) step is below the
    // tolerance: no trial runs are spent at the noise floor.
    {
      const std::vector<double> xg = step(1e-12);
      double dxg = 0;
      for (std::size_t i = 0; i < n; ++i)
        dxg = std::max(dxg, std::abs(xg[i] - x[i]) / std::max(std::abs(x[i]), 1.0));
      // The decrease of S the linear model predicts for that step.
      double predicted = 0;
      for (std::size_t i = 0; i < n; ++i)
      {
        const double di = xg[i] - x[i];
        predicted -= gvec[i] * di;
        for (std::size_t j = 0; j < n; ++j)
          predicted -= 0.5 * di * A[i][j] * (xg[j] - x[j]);
      }
      // (Only for a step inside the bounds: a clipped one says nothing.)
      if (!clamped and (dxg <= s.tolerance or predicted <= 1e-6 * current.cost))
      {
        reason = dxg <= s.tolerance
                     ? fmt::format("the Gauss-Newton step {:.2g} (relative) is below "
                                   "calibration.tolerance",
                                   dxg)
                     : fmt::format("the Gauss-Newton step would lower the misfit by "
                                   "{:.2g} (relative) < 1e-6",
                                   predicted / current.cost);
        --iteration; // no step taken
        break;
      }
    }
    // Trials: λ·10^j, j = 0 ... groups-1 at once (one per group); more
    // damping until one lowers the misfit.
    bool accepted = false, stalled = false;
    while (!accepted)
    {
      // n runs stay in reserve for the Jacobian at the accepted point.
      const int count = std::min(g.count, runs_left() - int(n));
      if (count < 1)
      {
        status = "max_runs";
        reason = fmt::format("calibration.max_runs = {} reached", s.max_runs);
        break;
      }
      std::vector<Evaluation> batch;
      std::vector<double> lams, xs_flat;
      std::vector<std::vector<double>> xs;
      for (int j = 0; j < count; ++j)
      {
        const double lam = lambda * std::pow(10.0, j);
        xs.push_back(step(lam));
        lams.push_back(lam);
        batch.push_back(Evaluation{to_p(xs.back()), {}, "trial", iteration});
      }
      batch = evaluate(batch);
      int best = -1;
      for (int j = 0; j < count; ++j)
        if (batch[j].ok() and batch[j].cost < current.cost
            and (best < 0 or batch[j].cost < batch[best].cost))
          best = j;
      if (best >= 0)
      {
        double dxmax = 0;
        for (std::size_t i = 0; i < n; ++i)
          dxmax = std::max(dxmax, std::abs(xs[best][i] - x[i]) / std::max(std::abs(x[i]), 1.0));
        const double reduction = (current.cost - batch[best].cost) / current.cost;
        std::string ps;
        for (std::size_t i = 0; i < n; ++i)
          ps += fmt::format(", {} = {:.6g}", s.parameters[i].short_name(), batch[best].p[i]);
        log->info("[calibrate] iteration {}: rms misfit {:.6g} -> {:.6g} {}{} (lambda {:.1e}; "
                  "{} runs of {}, {:.0f} s)",
                  iteration, rms(current.cost), rms(batch[best].cost), unit, ps, lams[best],
                  history.size(), s.max_runs, seconds_since(t_start));
        x = xs[best];
        current = batch[best];
        lambda = std::max(lams[best] / 10, 1e-12);
        accepted = true;
        have_jacobian = false;
        if (dxmax <= s.tolerance or reduction <= 1e-6)
        {
          reason = dxmax <= s.tolerance
                       ? fmt::format("relative parameter step {:.2g} <= calibration.tolerance",
                                     dxmax)
                       : fmt::format("the misfit decreased by {:.2g} (relative) < 1e-6", reduction);
          // The Jacobian at the fit, for the statistics; the fit stands if
          // one of its runs fails.
          const std::string converged_because = reason;
          if (!interrupted and !jacobian() and status == "failed")
          {
            status = "converged";
            reason = converged_because + "; no statistics: " + reason;
          }
          stalled = true;
        }
      }
      else
      {
        lambda *= std::pow(10.0, count);
        if (lambda > 1e10)
        {
          reason = "no step lowers the misfit (a minimum within the runs' numerical noise)";
          stalled = true;
          break;
        }
      }
      if (interrupted)
        break;
    }
    if (interrupted)
    {
      status = "interrupted";
      break;
    }
    if (stalled or status != "converged")
      break;
  }
  if (interrupted)
  {
    status = "interrupted";
    reason = io::signal_name(interrupted - 128);
  }

  // ---- statistics at the fit ----
  const std::vector<double> p_fit = current.p;
  const double nu = double(m) - double(n);
  double sigma2 = s.sigma > 0 ? s.sigma * s.sigma
                              : (nu > 0 ? 2 * current.cost / nu : nan);
  std::vector<double> se(n, nan), ci_lo(n, nan), ci_hi(n, nan), change10(n, nan);
  Matrix corr(n, std::vector<double>(n, nan));
  std::vector<std::string> poor(n);
  double condition = nan;
  const double tq = s.sigma > 0
                        ? calibration::normal_quantile(0.5 + s.confidence / 2)
                        : calibration::student_t_quantile(0.5 + s.confidence / 2,
                                                          std::max(nu, 1.0));
  if (have_jacobian and current.ok())
  {
    // In physical units: ∂r/∂p = ∂r/∂x / scale. Eigen-decomposition of the
    // column-normalised JᵀJ gives the (pseudo-)inverse and its conditioning.
    Matrix A(n, std::vector<double>(n, 0.0));
    for (std::size_t k = 0; k < m; ++k)
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n; ++j)
          A[i][j] += J[k][i] * J[k][j] / (scale[i] * scale[j]);
    std::vector<double> dn(n);
    for (std::size_t i = 0; i < n; ++i)
      dn[i] = std::sqrt(A[i][i]);
    Matrix An(n, std::vector<double>(n)), V;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        An[i][j] = dn[i] > 0 and dn[j] > 0 ? A[i][j] / (dn[i] * dn[j]) : (i == j ? 1.0 : 0.0);
    std::vector<double> l;
    symmetric_eigen(An, l, V);
    const double lmax = *std::max_element(l.begin(), l.end());
    const double lmin = *std::min_element(l.begin(), l.end());
    condition = lmin > 0 ? lmax / lmin : inf;
    // (JᵀJ)⁻¹ in physical units: the pseudo-inverse (eigenvalues below
    // 1e-14 of the largest dropped) for the correlations; a variance is
    // infinite where such a direction involves the parameter.
    Matrix Ainv(n, std::vector<double>(n, 0.0));
    std::vector<bool> unbounded(n, false);
    for (std::size_t i = 0; i < n; ++i)
    {
      unbounded[i] = !(dn[i] > 0);
      for (std::size_t k = 0; k < n; ++k)
        unbounded[i] = unbounded[i] or (!(l[k] > 1e-14 * lmax) and std::abs(V[i][k]) > 1e-6);
      for (std::size_t j = 0; j < n; ++j)
      {
        double v = 0;
        for (std::size_t k = 0; k < n; ++k)
          if (l[k] > 1e-14 * lmax)
            v += V[i][k] * V[j][k] / l[k];
        Ainv[i][j] = dn[i] > 0 and dn[j] > 0 ? v / (dn[i] * dn[j]) : 0.0;
      }
    }
    for (std::size_t i = 0; i < n; ++i)
    {
      se[i] = unbounded[i] ? inf : std::sqrt(sigma2 * Ainv[i][i]);
      ci_lo[i] = p_fit[i] - tq * se[i];
      ci_hi[i] = p_fit[i] + tq * se[i];
      for (std::size_t j = 0; j < n; ++j)
        corr[i][j] = Ainv[i][i] > 0 and Ainv[j][j] > 0
                         ? Ainv[i][j] / std::sqrt(Ainv[i][i] * Ainv[j][j])
                         : nan;
      // rms change of the curve for a 10 % change of p_i, the others refitted.
      const double ref = std::max(std::abs(p_fit[i]), 1e-3 * (upper[i] - lower[i]));
      change10[i] = unbounded[i] ? 0.0 : 0.1 * ref / std::sqrt(double(m) * Ainv[i][i]);
      if (unbounded[i])
        poor[i] = "the curve does not depend on it (singular JtJ)";
      else if (!(change10[i] >= resolution) and resolution > 0)
        poor[i] = fmt::format("a 10 % change (the others refitted) moves the curve by "
                              "{:.3g} {} rms, below the data resolution {:.3g} {} "
                              "(data.resolution x the data's range)",
                              change10[i], unit, resolution, unit);
      else if (std::isfinite(se[i]) and tq * se[i] > 0.5 * ref)
        poor[i] = fmt::format("its {:g} % confidence interval is +-{:.0f} %", 100 * s.confidence,
                              100 * tq * se[i] / ref);
    }
  }

  // ---- outputs ----
  const std::vector<std::string> short_keys = [&]
  {
    std::vector<std::string> k;
    for (auto& p : s.parameters)
      k.push_back(p.key);
    return k;
  }();
  if (rank == 0)
  {
    {
      std::ofstream h(results.staged("calibration.csv"));
      h << "run,iteration,purpose";
      for (auto& k : short_keys)
        h << "," << k;
      h << ",cost,rms,status,exit_code,wall_time,folder\n";
      for (std::size_t e = 0; e < history.size(); ++e)
      {
        const auto& ev = history[e];
        h << e + 1 << "," << ev.iteration << "," << ev.purpose;
        for (double v : ev.p)
          h << "," << fmt::format("{:.12g}", v);
        h << "," << fmt::format("{:.12g}", ev.cost) << ","
          << fmt::format("{:.12g}", ev.ok() ? rms(ev.cost) : nan) << ","
          << (ev.ok() ? "completed" : "failed") << "," << ev.code << ","
          << fmt::format("{:.4g}", ev.wall) << "," << fmt::format("runs/run_{:03d}", e + 1)
          << "\n";
      }
    }
    {
      std::ofstream f(results.staged("fit.csv"));
      f << "t,measured,weight,start,fitted,residual\n";
      for (std::size_t k = 0; k < m; ++k)
        f << fmt::format("{:.12g},{:.12g},{:.6g},{:.12g},{:.12g},{:.6g}\n", s.t[k], s.d[k],
                         s.w[k], y_start.empty() ? nan : y_start[k],
                         current.y.empty() ? nan : current.y[k],
                         current.y.empty() ? nan : current.y[k] - s.d[k]);
    }
    if (have_jacobian)
    {
      std::ofstream f(results.staged("jacobian.csv"));
      f << "t";
      for (auto& k : short_keys)
        f << ",d_model_d_" << k;
      f << "\n";
      for (std::size_t k = 0; k < m; ++k)
      {
        f << fmt::format("{:.12g}", s.t[k]);
        for (std::size_t i = 0; i < n; ++i)
          f << fmt::format(",{:.9g}", J[k][i] / scale[i] / std::sqrt(s.w[k]));
        f << "\n";
      }
    }
    std::ostringstream out;
    out << "# liquepipe calibrate summary (SI units)\n"
        << fmt::format("calibration = \"{}\"\nscene = \"{}\"\ndata = \"{}\"\nquantity = \"{}\"\n",
                       toml_escape(s.name), toml_escape(fs::absolute(s.scene).string()),
                       toml_escape(fs::absolute(s.data_file).string()), s.quantity)
        << fmt::format("status = \"{}\"\nreason = \"{}\"\n", status, toml_escape(reason))
        << fmt::format("runs = {}\niterations = {}\npoints = {}\n", history.size(), iteration, m)
        << fmt::format("rms_start = {:.9g}\nrms_final = {:.9g}\n",
                       std::isfinite(cost_start) ? rms(cost_start) : nan,
                       current.ok() ? rms(current.cost) : nan)
        << fmt::format("sigma = {:.9g}\nsigma_source = \"{}\"\nconfidence = {:g}\n",
                       std::sqrt(sigma2), s.sigma > 0 ? "data.sigma" : "residual",
                       s.confidence)
        << fmt::format("resolution = {:.9g}\ncondition_number = {:.6g}\nwall_time = {:.4g}\n",
                       resolution, condition, seconds_since(t_start));
    for (std::size_t i = 0; i < n; ++i)
      out << fmt::format("\n[parameters.\"{}\"]\nstart = {:.12g}\nvalue = {:.12g}\nlower = "
                         "{:.12g}\nupper = {:.12g}\nstandard_error = {:.6g}\nci_lower = "
                         "{:.9g}\nci_upper = {:.9g}\ncurve_change_10_percent = {:.6g}\n"
                         "at_bound = {}\npoorly_determined = {}\n",
                         s.parameters[i].key, start[i], p_fit[i], lower[i], upper[i], se[i],
                         ci_lo[i], ci_hi[i], change10[i],
                         p_fit[i] <= lower[i] or p_fit[i] >= upper[i] ? "true" : "false",
                         poor[i].empty() ? "false" : "true")
          << (poor[i].empty() ? "" : "why = \"" + toml_escape(poor[i]) + "\"\n") << "correlation = ["
          << [&]
      {
        std::string c;
        for (std::size_t j = 0; j < n; ++j)
          c += fmt::format("{}{:.6g}", j ? ", " : "", corr[i][j]);
        return c;
      }() << "]\n";
    // toml++ writes nan/inf as nan/inf: valid TOML.
    std::ofstream(results.staged("summary.toml")) << out.str();
    std::ofstream(results.staged("fitted.toml"))
        << "# " << s.scene.filename().string() << " with the values fitted by liquepipe "
        << "calibrate " << file.filename().string() << " (" << status << ")\n"
        << scene_text(base, s, p_fit, false);
  }
  results.commit();

  // ---- the report ----
  log->info("calibration '{}': {} ({}) after {} runs, {} iterations, {:.1f} s; rms misfit "
            "{:.6g} -> {:.6g} {}",
            s.name, status, reason, history.size(), iteration, seconds_since(t_start),
            std::isfinite(cost_start) ? rms(cost_start) : nan,
            current.ok() ? rms(current.cost) : nan, unit);
  for (std::size_t i = 0; i < n; ++i)
  {
    log->info("  {} = {:.6g} +- {:.3g} ({:g} % CI [{:.6g}, {:.6g}]; start {:g}); a 10 % "
              "change (the others refitted) moves the curve by {:.3g} {} rms",
              s.parameters[i].key, p_fit[i], tq * se[i], 100 * s.confidence, ci_lo[i],
              ci_hi[i], start[i], change10[i], unit);
    if (p_fit[i] <= lower[i] or p_fit[i] >= upper[i])
      log->warn("{} ended at its bound {:g}: the best fit may lie beyond it (the statistics "
                "treat it as free)",
                s.parameters[i].key, p_fit[i]);
    if (!poor[i].empty())
      log->warn("{} is poorly determined by this curve: {}", s.parameters[i].key, poor[i]);
    for (std::size_t j = i + 1; j < n; ++j)
      if (std::abs(corr[i][j]) > 0.99)
        log->warn("{} and {} are correlated ({:.4f}): the curve fixes a combination of them "
                  "better than either",
                  s.parameters[i].key, s.parameters[j].key, corr[i][j]);
  }
  if (options.resume)
  {
    MPI_Allreduce(MPI_IN_PLACE, &reused, 1, MPI_INT, MPI_SUM, comm);
    log->info("--resume: {} of the {} runs read from the earlier calibration's runs/", reused,
              history.size());
  }
  log->info("results in {}: summary.toml, fitted.toml (the scene with the fitted values), "
            "fit.csv, jacobian.csv, calibration.csv (every run)",
            dir.string());
  if (options.plots)
    io::run_plot_script(comm, "plot_calibration.py", dir, options.quiet);
  if (status == "interrupted")
    return interrupted ? interrupted : 130;
  return status == "failed" ? 2 : status == "max_runs" ? 3 : 0;
}

} // namespace liquepipe::app
