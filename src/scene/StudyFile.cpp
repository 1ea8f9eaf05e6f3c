#include "scene/StudyFile.h"

#include "format/CsvTable.h"
#include "scene/CaseFiles.h"

#include <cmath>
#include <sstream>

#include <fmt/format.h>

namespace liquepipe::io
{
namespace fs = std::filesystem;

std::string Variation::label(std::size_t i) const
{
  std::ostringstream s;
  if (auto v = values[i].as_floating_point())
    s << format_number(v->get()); // exact: study.csv holds what the case ran with
  else if (auto n = values[i].as_integer())
    s << n->get();
  else if (auto b = values[i].as_boolean())
    s << (b->get() ? "true" : "false");
  else if (auto t = values[i].as_string())
    s << t->get();
  else if (auto a = values[i].as_array())
  {
    // A list (a velocity table): its entries joined by spaces (CSV-safe).
    bool first = true;
    for (auto&& x : *a)
    {
      s << (first ? "" : " ") << format_number(x.value_or(0.0));
      first = false;
    }
  }
  return s.str();
}

StudySpec read_study(const fs::path& file)
{
  toml::table t = read_toml(file);
  StudySpec s;
  for (auto&& [k, v] : t)
    if (k.str() != "study" and k.str() != "vary")
      refuse(file, std::string(k.str()), "unknown table (a study file has [study] and [vary])");
  const toml::table* st = t["study"].as_table();
  if (!st)
    refuse(file, "study", "missing: [study] with command and scene");
  for (auto&& [k, v] : *st)
    if (k.str() != "name" and k.str() != "command" and k.str() != "scene"
        and k.str() != "grid")
      refuse(file, "study." + std::string(k.str()),
          "unknown (allowed: name, command, scene, grid)");
  s.name = (*st)["name"].value_or(file.stem().string());
  s.command = (*st)["command"].value_or(std::string());
  if (s.command != "run" and s.command != "drag" and s.command != "consolidate")
    refuse(file, "study.command", "'" + s.command
                                   + "' is not a command (allowed: \"run\", \"drag\", "
                                     "\"consolidate\")");
  const std::string scene = (*st)["scene"].value_or(std::string());
  if (scene.empty())
    refuse(file, "study.scene", "missing: the base scene file (relative to this file)");
  s.scene = relative_to(file, scene);
  if (!fs::is_regular_file(s.scene))
    refuse(file, "study.scene", "'" + s.scene.string() + "' is not a readable file");
  s.grid = (*st)["grid"].value_or(false);

  for_each_dotted_key(file, t, "vary",
                      "missing or empty: [vary] with \"table.key\" = [values] or { from, to, "
                      "count [, spacing = \"log\"] }",
                      [&](const std::string& key, const std::string& where, const toml::node& v)
  {
    Variation var;
    var.key = key;
    if (auto a = v.as_array())
    {
      if (a->empty())
        refuse(file, where, "empty list of values");
      for (auto&& x : *a)
      {
        if (!(x.is_number() or x.is_string() or x.is_boolean() or x.is_array()))
          refuse(file, where, "values must be numbers, strings, booleans or lists "
                           "(e.g. a velocity table)");
        var.values.push_back(x);
      }
    }
    else if (auto r = v.as_table())
    {
      const auto from = (*r)["from"].value<double>(), to = (*r)["to"].value<double>();
      const auto count = (*r)["count"].value<std::int64_t>();
      const std::string spacing = (*r)["spacing"].value_or(std::string("linear"));
      if (!from or !to or !count)
        refuse(file, where, "a range needs from, to (numbers) and count (a whole number)");
      if (*count < 1 or *count > 10000)
        refuse(file, where + ".count", fmt::format("{} is out of range (1 ... 10000)", *count));
      if (spacing != "linear" and spacing != "log")
        refuse(file, where + ".spacing", "'" + spacing + "' (allowed: \"linear\", \"log\")");
      if (spacing == "log" and !(*from > 0 and *to > 0))
        refuse(file, where, "log spacing needs from > 0 and to > 0");
      for (std::int64_t i = 0; i < *count; ++i)
      {
        const double f = *count == 1 ? 0.0 : double(i) / double(*count - 1);
        const double x = spacing == "log"
                             ? std::exp(std::log(*from) + f * (std::log(*to) - std::log(*from)))
                             : *from + f * (*to - *from);
        var.values.push_back(x);
      }
    }
    else
      refuse(file, where, "must be a list of values or a range table { from, to, count }");
    s.vary.push_back(std::move(var));
  });
  // The cases: a grid over all keys, or the lists side by side.
  if (s.grid)
  {
    std::vector<std::size_t> idx(s.vary.size(), 0);
    while (true)
    {
      s.cases.push_back(idx);
      std::size_t k = 0;
      while (k < idx.size() and ++idx[k] == s.vary[k].values.size())
        idx[k++] = 0;
      if (k == idx.size())
        break;
    }
  }
  else
  {
    const std::size_t n = s.vary[0].values.size();
    for (auto& v : s.vary)
      if (v.values.size() != n)
        refuse(file, "vary.\"" + v.key + "\"",
            fmt::format("has {} values, \"{}\" has {}: lists side by side must be "
                        "equally long (or set study.grid = true for all combinations)",
                        v.values.size(), s.vary[0].key, n));
    for (std::size_t i = 0; i < n; ++i)
      s.cases.push_back(std::vector<std::size_t>(s.vary.size(), i));
  }
  if (s.cases.size() > 10000)
    refuse(file, "vary", fmt::format("{} cases; at most 10000", s.cases.size()));
  return s;
}

/// The base scene with the case's values set (tables created as needed;
/// a whole number stays an integer where the base scene has one).
std::string case_scene(const toml::table& base, const StudySpec& s, std::size_t c)
{
  toml::table t = base;
  for (std::size_t k = 0; k < s.vary.size(); ++k)
    set_key(t, s.vary[k].key, s.vary[k].values[s.cases[c][k]]);
  std::ostringstream out;
  out << "# liquepipe study case " << c + 1 << "\n" << t << "\n";
  return out.str();
}


} // namespace liquepipe::io
