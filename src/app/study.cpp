// liquepipe study: one base scene, some keys varied, the cases spread over
// groups of MPI ranks (independent scenes are where a small cluster pays).
// read (scene/StudyFile) → check every case → run them over the rank groups
// (calibration/ModelRuns) → study.csv, study.toml → plots.
#include "app/cases.h"
#include "app/commands.h"
#include "common/Clock.h"

#include "calibration/ModelRuns.h"
#include "format/CsvTable.h"
#include "format/Results.h"
#include "format/Summary.h"
#include "scene/CaseFiles.h"
#include "scene/StudyFile.h"

#include <algorithm>
#include <chrono>
#include <map>

#include <fmt/format.h>
#include <spdlog/sinks/null_sink.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <toml++/toml.h>

namespace liquepipe::app
{

namespace
{
namespace fs = std::filesystem;

/// Every case scene, checked as its command would check it, before any runs.
std::vector<std::string> case_scenes(const io::StudySpec& s, const fs::path& file)
{
  const toml::table base = io::read_toml(s.scene);
  if (s.command == "drag")
    for (auto& v : s.vary)
      if (!base.at_path(v.key))
        io::refuse(file, "vary.\"" + v.key + "\"",
                   "is not a key of the base scene " + s.scene.string()
                       + " (a drag study varies keys its scene sets)");
  std::vector<std::string> texts;
  for (std::size_t c = 0; c < s.cases.size(); ++c)
  {
    texts.push_back(io::case_scene(base, s, c));
    try
    {
      cases::check_scene(s.command, texts.back(), s.scene.string());
    }
    catch (const std::exception& e)
    {
      throw std::runtime_error(fmt::format("{}: case {} refused before any case ran: {}",
                                           file.string(), c + 1, e.what()));
    }
  }
  return texts;
}

/// The progress lines of a group: its leader writes them to stdout (the
/// groups run side by side, so each reports its own cases).
std::shared_ptr<spdlog::logger> group_log(const calibration::RankGroups& g, bool quiet)
{
  std::shared_ptr<spdlog::logger> log;
  if (g.leader)
    log = std::make_shared<spdlog::logger>("study",
                                           std::make_shared<spdlog::sinks::stdout_sink_mt>());
  else
    log = std::make_shared<spdlog::logger>("study",
                                           std::make_shared<spdlog::sinks::null_sink_mt>());
  log->set_pattern("%v");
  log->set_level(quiet ? spdlog::level::warn : spdlog::level::info);
  log->flush_on(spdlog::level::info);
  return log;
}

/// Run every case on its group (case c on group c mod groups).
std::vector<calibration::RunOutcome>
run_cases(const io::StudySpec& s, const std::vector<std::string>& texts,
          const calibration::RankGroups& g, const fs::path& dir, const CommonOptions& options)
{
  const std::size_t n = s.cases.size();
  std::size_t mine = 0, done = 0;
  for (std::size_t c = 0; c < n; ++c)
    mine += g.owner(c) == g.index;
  auto progress = group_log(g, options.quiet());
  const auto t0 = Clock::now();
  return calibration::run_batch(
      g, n, 0,
      [&](std::size_t c, MPI_Comm group)
      {
        calibration::RunOutcome o;
        if (io::stop_requested(group))
        {
          o.code = 130;
          return o;
        }
        const cases::CaseResult r = cases::run_case(
            group, s.command, texts[c], dir / fmt::format("case_{:03d}.toml", c + 1),
            dir / fmt::format("case_{:03d}", c + 1), options);
        o.code = r.code, o.wall = r.wall, o.message = r.error;
        ++done;
        std::string values;
        for (std::size_t k = 0; k < s.vary.size(); ++k)
          values += (k ? ", " : "") + s.vary[k].key + " = " + s.vary[k].label(s.cases[c][k]);
        const double elapsed = seconds_since(t0);
        progress->info("[study] case {}/{} ({}): {} in {:.1f} s (ranks {}-{}; this group "
                       "{}/{} done, ETA {:.0f} s){}{}",
                       c + 1, n, values, r.code == 0 ? "completed" : "FAILED", r.wall,
                       g.index * g.size, g.index * g.size + g.size - 1, done, mine,
                       elapsed / double(done) * double(mine - done),
                       r.error.empty() ? "" : ": ", r.error);
        return o;
      });
}

/// study.csv: the varied values, each case's status, and its summary
/// numbers (a name the study uses itself gets the prefix "case_").
int write_table(MPI_Comm comm, const io::StudySpec& s,
                const std::vector<calibration::RunOutcome>& runs, const fs::path& dir,
                const io::ResultsDirectory& results)
{
  const std::size_t n = runs.size();
  std::vector<std::map<std::string, double>> numbers(n);
  std::vector<std::string> case_columns;
  for (std::size_t c = 0; c < n; ++c)
    for (auto& [k, v] : io::summary_numbers(dir / fmt::format("case_{:03d}", c + 1) / "summary.toml"))
    {
      numbers[c][k] = v;
      if (std::find(case_columns.begin(), case_columns.end(), k) == case_columns.end())
        case_columns.push_back(k);
    }
  std::vector<std::string> columns = {"case"};
  for (auto& v : s.vary)
    columns.push_back(v.key);
  for (const char* c : {"status", "exit_code", "wall_time", "folder"})
    columns.push_back(c);
  const std::size_t own = columns.size();
  for (auto& k : case_columns)
    columns.push_back(std::find(columns.begin(), columns.begin() + own, k) != columns.begin() + own
                          ? "case_" + k
                          : k);
  io::CsvTable table(comm, results.staged("study.csv"), columns);
  int failed = 0;
  for (std::size_t c = 0; c < n; ++c)
  {
    const int code = runs[c].code;
    failed += code != 0;
    auto row = table.row().set("case", double(c + 1));
    for (std::size_t k = 0; k < s.vary.size(); ++k)
      row.set_text(s.vary[k].key, s.vary[k].label(s.cases[c][k]));
    row.set_text("status", code == 0 ? "completed" : code == 130 ? "not run" : "failed");
    row.set("exit_code", code).set("wall_time", runs[c].wall);
    row.set_text("folder", fmt::format("case_{:03d}", c + 1));
    for (std::size_t k = 0; k < case_columns.size(); ++k)
      if (numbers[c].count(case_columns[k]))
        row.set(columns[own + k], numbers[c][case_columns[k]]);
    table.write(row);
  }
  io::Summary study;
  study.set("study.name", s.name).set("study.command", s.command);
  study.set("study.scene", fs::absolute(s.scene).string()).set("study.grid", s.grid);
  study.write(comm, results.staged("study.toml"), {"the study as run"});
  return failed;
}
} // namespace

int study(MPI_Comm comm, const CommonOptions& options, int group_size)
{
  const auto t_start = Clock::now();
  calibration::RankGroups g(comm, group_size); // checks --group-size first
  // Everything is read and every case scene checked before any case runs.
  const io::StudySpec s = io::read_study(options.scene_file);
  const std::vector<std::string> texts = case_scenes(s, options.scene_file);
  const fs::path dir = options.out_dir ? *options.out_dir : fs::path("results") / s.name;
  std::string keys;
  for (auto& v : s.vary)
    keys += (keys.empty() ? "" : ", ") + v.key;
  logger()->info("liquepipe study '{}': {} {} case(s) of {} ({} varied: {}), on {} group(s) "
                 "of {} rank(s); output to {}",
                 s.name, s.cases.size(), s.command, s.scene.string(), s.vary.size(), keys,
                 g.count, g.size, dir.string());
  io::ResultsDirectory results(comm, dir);
  const auto runs = run_cases(s, texts, g, dir, options);
  const int failed = write_table(comm, s, runs, dir, results);
  results.commit();
  double serial = 0;
  for (auto& r : runs)
    serial += r.wall;
  logger()->info("study '{}': {} case(s), {} failed; wall {:.1f} s (the cases took {:.1f} s "
                 "together: {:.2f}x); study.csv in {}",
                 s.name, runs.size(), failed, seconds_since(t_start), serial,
                 serial / std::max(seconds_since(t_start), 1e-9), dir.string());
  if (options.plots)
    io::run_plot(comm, "study", dir, options.quiet());
  return failed ? 2 : 0;
}

} // namespace liquepipe::app
