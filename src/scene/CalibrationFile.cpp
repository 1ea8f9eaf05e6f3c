#include "scene/CalibrationFile.h"

#include "format/CsvTable.h"
#include "pipe/PipeTable.h"
#include "scene/CaseFiles.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include <fmt/format.h>

namespace liquepipe::io
{
namespace
{
namespace fs = std::filesystem;
constexpr double nan = std::numeric_limits<double>::quiet_NaN();
constexpr double inf = std::numeric_limits<double>::infinity();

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

/// The table `name` of the file, which must be there and hold only `allowed`.
const toml::table& required_table(const fs::path& file, const toml::table& t,
                                  const std::string& name, const std::string& missing,
                                  const std::vector<std::string>& allowed)
{
  const toml::table* table = t[name].as_table();
  if (!table)
    refuse(file, name, missing);
  allow_only(*table, file, name, allowed);
  return *table;
}

/// [calibration]: the scene and the method's settings.
void read_method(CalibrationSpec& s, const toml::table& t)
{
  const fs::path& file = s.file;
  const toml::table* ct = &required_table(
      file, t, "calibration", "missing: [calibration] with the base scene",
      {"name", "scene", "max_runs", "difference_step", "tolerance", "confidence", "damping"});
  s.name = string_key(*ct, "name", file, "calibration.name", file.stem().string());
  const std::string scene = string_key(*ct, "scene", file, "calibration.scene", "");
  if (scene.empty())
    refuse(file, "calibration.scene", "missing: the base scene of `liquepipe run` (relative to "
                                      "this file)");
  s.scene = relative_to(file, scene);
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
}

/// [data]: the curve's file, columns, quantity and how to read it.
void read_data_keys(CalibrationSpec& s, const toml::table& t)
{
  const fs::path& file = s.file;
  const toml::table* dt = &required_table(
      file, t, "data", "missing: [data] with file, value (its column) and quantity",
      {"file", "time", "value", "quantity", "scale", "weight", "sigma", "window", "resolution"});
  const std::string data = string_key(*dt, "file", file, "data.file", "");
  if (data.empty())
    refuse(file, "data.file", "missing: the measured curve, a CSV file with a header line");
  s.data_file = relative_to(file, data);
  s.time_column = string_key(*dt, "time", file, "data.time", "t");
  s.value_column = string_key(*dt, "value", file, "data.value", "");
  if (s.value_column.empty())
    refuse(file, "data.value", "missing: the name of the CSV column with the measured values");
  s.weight_column = string_key(*dt, "weight", file, "data.weight", "");
  s.quantity = string_key(*dt, "quantity", file, "data.quantity", "");
  const auto& q = pipe_curve_columns();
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
}

/// [set]: fixed changes to the base scene (e.g. consolidation.start_time).
void check_set(const CalibrationSpec& s, const toml::table& t)
{
  const toml::node* st = t.get("set");
  if (!st)
    return;
  if (!st->is_table())
    refuse(s.file, "set", "must be a table of \"table.key\" = value");
  for (auto&& [k, v] : *st->as_table())
  {
    const std::string key(k.str());
    require_dotted(s.file, "set.\"" + key + "\"", key, "consolidation.start_time");
    if (v.is_table())
      refuse(s.file, "set.\"" + key + "\"", "must be a value (number, string, boolean, list)");
  }
}

/// [parameters]: "table.key" = { start, lower, upper }.
void read_parameters(CalibrationSpec& s, const toml::table& t)
{
  const fs::path& file = s.file;
  for_each_dotted_key(file, t, "parameters",
                      "missing or empty: [parameters] with \"table.key\" = { start = ..., lower "
                      "= ..., upper = ... }",
                      [&](const std::string& key, const std::string& where, const toml::node& v)
  {
    CalibrationParameter p;
    p.key = key;
    const toml::table* r = v.as_table();
    if (!r)
      refuse(file, where, "must be a table { start = ..., lower = ..., upper = ... }");
    allow_only(*r, file, where, {"start", "lower", "upper", "typical"});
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
    // The typical magnitude: the scale of a 10 % change where the fitted
    // value is 0 or below it (and the fit's unit at start = 0); a start of 0
    // says nothing of it, and the bounds' width is arbitrary.
    if (r->get("typical"))
    {
      p.typical = number(*r, "typical", file, where + ".typical", 0, 0, 1e300,
                         "a finite number > 0: the parameter's typical magnitude, its units");
      if (!(p.typical > 0))
        refuse(file, where + ".typical",
               fmt::format("{:g} is out of range (> 0: the parameter's typical magnitude, in "
                           "its units)",
                           p.typical));
    }
    else if (p.start == 0)
      refuse(file, where + ".typical",
             "missing: with start = 0 the parameter needs `typical` = its typical magnitude "
             "(> 0, in its units): a 10 % change of 0 is no change, so the fit's scale and "
             "the identifiability measure (the curve's change for 10 % of it) take this one");
    p.scale = p.start != 0 ? std::abs(p.start) : p.typical;
    for (auto& o : s.parameters)
      if (o.key == p.key)
        refuse(file, where, "listed twice");
    s.parameters.push_back(p);
  });
  if (s.parameters.size() > 20)
    refuse(file, "parameters", fmt::format("{} parameters; at most 20", s.parameters.size()));
}

/// The measured curve: times strictly increasing, finite values, weights >= 0.
void read_curve(CalibrationSpec& s)
{
  const fs::path& file = s.file;
  CsvData data;
  try
  {
    data = CsvData::read(s.data_file);
  }
  catch (const std::exception& e)
  {
    refuse(file, "data.file", e.what());
  }
  const int ct = data.column(s.time_column), cv = data.column(s.value_column);
  const int cw = s.weight_column.empty() ? -1 : data.column(s.weight_column);
  const std::string columns = "'" + s.data_file.string() + "' has the columns " + data.header_list();
  if (ct < 0)
    refuse(file, "data.time", "no column '" + s.time_column + "': " + columns);
  if (cv < 0)
    refuse(file, "data.value", "no column '" + s.value_column + "': " + columns);
  if (!s.weight_column.empty() and cw < 0)
    refuse(file, "data.weight", "no column '" + s.weight_column + "': " + columns);
  double previous = -inf;
  for (std::size_t i = 0; i < data.rows(); ++i)
  {
    auto cell = [&](int c, const std::string& key, const std::string& column)
    {
      const double x = data.number(i, c);
      if (!std::isfinite(x))
        refuse(file, key, fmt::format("'{}' line {}: column '{}' is not a finite number",
                                      s.data_file.string(), data.line(i), column));
      return x;
    };
    const double ti = cell(ct, "data.time", s.time_column);
    const double di = cell(cv, "data.value", s.value_column);
    const double wi = cw >= 0 ? cell(cw, "data.weight", s.weight_column) : 1.0;
    if (!(ti > previous))
      refuse(file, "data.time", fmt::format("'{}' line {}: time {:g} s is not after the "
                                            "previous {:g} s (times must increase strictly)",
                                            s.data_file.string(), data.line(i), ti, previous));
    previous = ti;
    if (wi < 0)
      refuse(file, "data.weight", fmt::format("'{}' line {}: weight {:g} < 0",
                                              s.data_file.string(), data.line(i), wi));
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
}
} // namespace

CalibrationSpec read_calibration(const fs::path& file)
{
  CalibrationSpec s;
  s.file = file;
  s.file_table = read_toml(file);
  const toml::table& t = s.file_table;
  allow_only(t, file, "", {"calibration", "data", "parameters", "set"});
  read_method(s, t);
  read_data_keys(s, t);
  check_set(s, t);
  read_parameters(s, t);
  read_curve(s);
  return s;
}

toml::table calibration_base_scene(const CalibrationSpec& s)
{
  toml::table base = read_toml(s.scene);
  if (const toml::table* st = s.file_table["set"].as_table())
    for (auto&& [k, v] : *st)
    {
      for (auto& p : s.parameters)
        if (p.key == std::string(k.str()))
          refuse(s.file, "set.\"" + p.key + "\"", "is also a parameter to fit");
      try
      {
        set_key(base, std::string(k.str()), v);
      }
      catch (const std::exception& e)
      {
        refuse(s.file, "set.\"" + std::string(k.str()) + "\"", e.what());
      }
    }
  return base;
}

std::string calibration_scene_text(const toml::table& base, const CalibrationSpec& s,
                                   const std::vector<double>& p, bool for_runs)
{
  toml::table t = base;
  for (std::size_t i = 0; i < p.size(); ++i)
    set_key(t, s.parameters[i].key, toml::value<double>(p[i]));
  if (for_runs)
  {
    set_key(t, "output.xdmf", toml::value<bool>(false));
    set_key(t, "output.checkpoints", toml::value<bool>(false));
  }
  std::ostringstream out;
  out << t << "\n";
  return out.str();
}

} // namespace liquepipe::io
