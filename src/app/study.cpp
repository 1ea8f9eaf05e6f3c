// liquepipe study: one base scene, some keys varied, the cases spread over
// groups of MPI ranks (independent scenes are where a small cluster pays).
#include "cases.h"
#include "commands.h"

#include "../io/ConsolidationScene.h"
#include "../io/Results.h"
#include "../io/RunScene.h"
#include "../io/Scene.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

namespace liquepipe::app
{

namespace
{
namespace fs = std::filesystem;

/// One varied key and its values (numbers, or strings / booleans).
struct Variation
{
  std::string key;
  toml::array values;
  std::string label(std::size_t i) const
  {
    std::ostringstream s;
    if (auto v = values[i].as_floating_point())
      s << fmt::format("{:g}", v->get());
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
        s << (first ? "" : " ") << fmt::format("{:g}", x.value_or(0.0));
        first = false;
      }
    }
    return s.str();
  }
};

struct StudySpec
{
  std::string name, command;
  fs::path scene;
  bool grid = false;
  std::vector<Variation> vary;
  /// Per case: the index of each variation's value.
  std::vector<std::vector<std::size_t>> cases;
};

using cases::refuse;

StudySpec read_study(const fs::path& file)
{
  toml::table t = cases::read_toml(file);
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
  s.scene = cases::relative_to(file, scene);
  if (!fs::is_regular_file(s.scene))
    refuse(file, "study.scene", "'" + s.scene.string() + "' is not a readable file");
  s.grid = (*st)["grid"].value_or(false);

  const toml::table* vt = t["vary"].as_table();
  if (!vt or vt->empty())
    refuse(file, "vary", "missing or empty: [vary] with \"table.key\" = [values] or "
                      "{ from, to, count [, spacing = \"log\"] }");
  for (auto&& [k, v] : *vt)
  {
    Variation var;
    var.key = std::string(k.str());
    const std::string where = "vary.\"" + var.key + "\"";
    cases::require_dotted(file, where, var.key, "rheology.viscosity_gain");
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
  }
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
    cases::set_key(t, s.vary[k].key, s.vary[k].values[s.cases[c][k]]);
  std::ostringstream out;
  out << "# liquepipe study case " << c + 1 << "\n" << t << "\n";
  return out.str();
}

} // namespace

int study(MPI_Comm comm, const CommonOptions& options, int group_size)
{
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  auto seconds_since = [](clock::time_point t)
  { return std::chrono::duration<double>(clock::now() - t).count(); };
  auto log = io::logger();
  int rank, ranks;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  cases::Groups g(comm, group_size); // checks --group-size first

  // Everything is read and every case scene checked before any case runs.
  const StudySpec s = read_study(options.scene_file);
  const toml::table base = cases::read_toml(s.scene);
  if (s.command == "drag")
    for (auto& v : s.vary)
      if (!base.at_path(v.key))
        refuse(options.scene_file, "vary.\"" + v.key + "\"",
            "is not a key of the base scene " + s.scene.string()
                + " (a drag study varies keys its scene sets)");
  std::vector<std::string> texts;
  for (std::size_t c = 0; c < s.cases.size(); ++c)
  {
    texts.push_back(case_scene(base, s, c));
    try
    {
      cases::check_scene(s.command, texts.back(), s.scene.string());
    }
    catch (const std::exception& e)
    {
      std::string what = e.what();
      throw std::runtime_error(fmt::format("{}: case {} refused before any case ran: {}",
                                           options.scene_file.string(), c + 1, what));
    }
  }
  const fs::path dir = options.out_dir ? *options.out_dir : fs::path("results") / s.name;
  const int groups = g.count, group = g.index;
  std::string keys;
  for (auto& v : s.vary)
    keys += (keys.empty() ? "" : ", ") + v.key;
  log->info("liquepipe study '{}': {} {} case(s) of {} ({} varied: {}), on {} group(s) "
            "of {} rank(s); output to {}",
            s.name, s.cases.size(), s.command, s.scene.string(), s.vary.size(), keys,
            groups, group_size, dir.string());

  io::ResultsDirectory results(comm, dir);
  MPI_Comm gcomm = g.comm;
  const int grank = g.leader ? 0 : 1;

  // Cases k = group, group + groups, ...: static, each case on one group.
  const std::size_t n = s.cases.size();
  std::vector<int> codes(n, 0);
  std::vector<double> walls(n, 0.0);
  std::size_t mine = 0, done = 0;
  for (std::size_t c = group; c < n; c += groups)
    ++mine;
  const auto t_cases = clock::now();
  for (std::size_t c = group; c < n; c += groups)
  {
    if (io::stop_requested(gcomm))
    {
      codes[c] = 130;
      continue;
    }
    const fs::path case_dir = dir / fmt::format("case_{:03d}", c + 1);
    const fs::path input = dir / fmt::format("case_{:03d}.toml", c + 1);
    const cases::CaseResult r
        = cases::run_case(gcomm, s.command, texts[c], input, case_dir, options);
    const int code = r.code;
    const std::string& error = r.error;
    codes[c] = code;
    walls[c] = r.wall;
    ++done;
    if (grank == 0)
    {
      std::string values;
      for (std::size_t k = 0; k < s.vary.size(); ++k)
        values += (k ? ", " : "") + s.vary[k].key + " = " + s.vary[k].label(s.cases[c][k]);
      const double elapsed = seconds_since(t_cases);
      std::fprintf(stdout,
                   "[study] case %zu/%zu (%s): %s in %.1f s (ranks %d-%d; this group "
                   "%zu/%zu done, ETA %.0f s)%s%s\n",
                   c + 1, n, values.c_str(), code == 0 ? "completed" : "FAILED",
                   walls[c], group * group_size, group * group_size + group_size - 1,
                   done, mine, elapsed / done * (mine - done),
                   error.empty() ? "" : ": ", error.c_str());
      std::fflush(stdout);
    }
  }
  // Group leaders hold their cases' codes and times.
  if (rank % group_size != 0)
  {
    std::fill(codes.begin(), codes.end(), 0);
    std::fill(walls.begin(), walls.end(), 0.0);
  }
  MPI_Allreduce(MPI_IN_PLACE, codes.data(), int(n), MPI_INT, MPI_MAX, comm);
  MPI_Allreduce(MPI_IN_PLACE, walls.data(), int(n), MPI_DOUBLE, MPI_MAX, comm);

  // study.csv: the varied values and each case's summary numbers.
  int failed = 0;
  if (rank == 0)
  {
    std::vector<std::vector<std::pair<std::string, double>>> numbers(n);
    std::vector<std::string> columns;
    for (std::size_t c = 0; c < n; ++c)
    {
      numbers[c] = cases::summary_numbers(dir / fmt::format("case_{:03d}", c + 1) / "summary.toml");
      for (auto& [k, v] : numbers[c])
        if (std::find(columns.begin(), columns.end(), k) == columns.end())
          columns.push_back(k);
    }
    std::ofstream csv(results.staged("study.csv"));
    csv << "case";
    for (auto& v : s.vary)
      csv << "," << v.key;
    csv << ",status,exit_code,wall_time,folder";
    // The case's own numbers; a name the study uses itself (wall_time) gets
    // the prefix "case_".
    for (auto& k : columns)
    {
      bool clash = k == "case" or k == "status" or k == "exit_code" or k == "wall_time"
                   or k == "folder";
      for (auto& v : s.vary)
        clash = clash or v.key == k;
      csv << "," << (clash ? "case_" : "") << k;
    }
    csv << "\n";
    for (std::size_t c = 0; c < n; ++c)
    {
      failed += codes[c] != 0;
      csv << c + 1;
      for (std::size_t k = 0; k < s.vary.size(); ++k)
        csv << "," << s.vary[k].label(s.cases[c][k]);
      csv << "," << (codes[c] == 0 ? "completed" : codes[c] == 130 ? "not run" : "failed")
          << "," << codes[c] << "," << fmt::format("{:.4g}", walls[c]) << ","
          << fmt::format("case_{:03d}", c + 1);
      std::map<std::string, double> m(numbers[c].begin(), numbers[c].end());
      for (auto& k : columns)
        csv << "," << (m.count(k) ? fmt::format("{:.12g}", m[k]) : std::string());
      csv << "\n";
    }
    std::ofstream(results.staged("study.toml"))
        << "# the study as run\n[study]\nname = \"" << s.name << "\"\ncommand = \""
        << s.command << "\"\nscene = \"" << fs::absolute(s.scene).string()
        << "\"\ngrid = " << (s.grid ? "true" : "false") << "\n";
  }
  MPI_Bcast(&failed, 1, MPI_INT, 0, comm);
  results.commit();
  double serial = 0;
  for (double w : walls)
    serial += w;
  log->info("study '{}': {} case(s), {} failed; wall {:.1f} s (the cases took {:.1f} s "
            "together: {:.2f}x); study.csv in {}",
            s.name, n, failed, seconds_since(t_start), serial,
            serial / std::max(seconds_since(t_start), 1e-9), dir.string());
  if (options.plots)
    io::run_plot_script(comm, "plot_study.py", dir, options.quiet);
  return failed ? 2 : 0;
}

} // namespace liquepipe::app
