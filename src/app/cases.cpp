// liquepipe — derived scenes and case runs over rank groups (study, calibrate).
#include "cases.h"

#include "../io/ConsolidationScene.h"
#include "../io/Results.h"
#include "../io/RunScene.h"
#include "../io/Scene.h"

#include <chrono>
#include <cmath>
#include <fstream>

#include <fmt/format.h>

namespace liquepipe::app::cases
{
namespace fs = std::filesystem;

toml::table read_toml(const fs::path& file)
{
  try
  {
    return toml::parse_file(file.string());
  }
  catch (const toml::parse_error& e)
  {
    throw std::runtime_error(fmt::format("{}: not valid TOML (line {}): {}", file.string(),
                                         e.source().begin.line, e.description()));
  }
}

void refuse(const fs::path& file, const std::string& key, const std::string& what)
{
  throw std::runtime_error(file.string() + ": key '" + key + "': " + what);
}

fs::path relative_to(const fs::path& file, const std::string& value)
{
  return fs::path(value).is_absolute() ? fs::path(value) : file.parent_path() / value;
}

void require_dotted(const fs::path& file, const std::string& where, const std::string& key,
                    const std::string& example)
{
  if (key.find('.') == std::string::npos)
    refuse(file, where, "must be a dotted scene key in quotes, e.g. \"" + example + "\"");
}

void set_key(toml::table& t, const std::string& key, const toml::node& value)
{
  toml::table* tab = &t;
  std::size_t start = 0;
  for (std::size_t dot; (dot = key.find('.', start)) != std::string::npos; start = dot + 1)
  {
    const std::string part = key.substr(start, dot - start);
    if (!tab->contains(part))
      tab->insert(part, toml::table{});
    tab = (*tab)[part].as_table();
    if (!tab)
      throw std::runtime_error("'" + key + "' runs through a value, not a table");
  }
  const std::string leaf = key.substr(start);
  const toml::node* old = tab->get(leaf);
  if (old and old->is_integer() and value.is_floating_point()
      and std::floor(value.as_floating_point()->get()) == value.as_floating_point()->get()
      and std::abs(value.as_floating_point()->get()) < 9e18) // representable
    tab->insert_or_assign(leaf, std::int64_t(value.as_floating_point()->get()));
  else if (old and old->is_floating_point() and value.is_integer())
    tab->insert_or_assign(leaf, double(value.as_integer()->get()));
  else
    tab->insert_or_assign(leaf, value);
}

void check_scene(const std::string& command, const std::string& text, const std::string& name)
{
  io::Scene scene = io::Scene::from_string(text, name);
  if (command == "run")
  {
    io::read_scene_name(scene);
    io::read_run(scene);
    scene.check_no_unknown_keys();
  }
  else if (command == "consolidate")
  {
    io::read_scene_name(scene);
    auto p = io::read_consolidation_parameters(scene);
    io::read_consolidation_output(scene, p);
    scene.check_no_unknown_keys();
  }
}

std::vector<std::pair<std::string, double>> summary_numbers(const fs::path& file)
{
  std::vector<std::pair<std::string, double>> out;
  try
  {
    toml::table t = toml::parse_file(file.string());
    for (auto&& [k, v] : t)
      if (auto x = v.value<double>(); x and !v.is_boolean())
        out.emplace_back(std::string(k.str()), *x);
  }
  catch (const std::exception&)
  {
  }
  return out;
}

CaseResult run_case(MPI_Comm group, const std::string& command, const std::string& text,
                    const fs::path& input, const fs::path& case_dir,
                    const CommonOptions& options)
{
  int grank;
  MPI_Comm_rank(group, &grank);
  if (grank == 0)
    std::ofstream(input) << text;
  MPI_Barrier(group);
  CommonOptions o = options;
  o.scene_file = input;
  o.out_dir = case_dir;
  o.quiet = true;
  o.plots = false;
  o.verify = false;
  o.restart_dir.reset();
  CaseResult r;
  const auto t0 = std::chrono::steady_clock::now();
  // The case's own log is kept to warnings (its results are in its folder).
  auto log = io::logger();
  const auto level = log->level();
  log->set_level(spdlog::level::warn);
  try
  {
    r.code = command == "run"    ? run(group, o)
             : command == "drag" ? drag(group, o)
                                 : consolidate(group, o);
  }
  catch (const std::exception& e)
  {
    r.code = 1;
    r.error = e.what();
  }
  log->set_level(level);
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

Groups::Groups(MPI_Comm world, int group_size)
{
  int rank, ranks;
  MPI_Comm_rank(world, &rank);
  MPI_Comm_size(world, &ranks);
  if (group_size < 1 or group_size > ranks or ranks % group_size != 0)
    throw std::runtime_error(fmt::format(
        "--group-size {}: must divide the number of MPI ranks ({}) (ranks per case)",
        group_size, ranks));
  size = group_size;
  count = ranks / group_size;
  index = rank / group_size;
  leader = rank % group_size == 0;
  MPI_Comm_split(world, index, rank, &comm);
}

Groups::~Groups()
{
  if (comm != MPI_COMM_NULL)
    MPI_Comm_free(&comm);
}

} // namespace liquepipe::app::cases
