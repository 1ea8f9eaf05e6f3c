// liquepipe — derived scenes and case runs over rank groups (study, calibrate).
#include "app/cases.h"
#include "common/Clock.h"

#include "scene/DragScene.h"
#include "scene/PlaneConsolidationScene.h"
#include "format/Results.h"
#include "scene/RunScene.h"
#include "scene/Scene.h"

#include <chrono>
#include <fstream>

#include <fmt/format.h>

namespace liquepipe::app::cases
{
namespace fs = std::filesystem;

void check_scene(const std::string& command, const std::string& text, const std::string& name)
{
  // The commands' own readers (each refuses the keys it did not use).
  io::Scene scene = io::Scene::from_string(text, name);
  if (command == "run")
  {
    io::read_scene_name(scene);
    io::read_run(scene);
    scene.check_no_unknown_keys();
  }
  else if (command == "consolidate")
    io::read_consolidate(scene);
  else if (command == "drag")
    io::read_drag(scene);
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
  o.verbosity = Verbosity::quiet;
  o.plots = false;
  o.verify = false;
  o.restart_dir.reset();
  CaseResult r;
  const auto t0 = Clock::now();
  // The case's own log is kept to warnings (its results are in its folder).
  auto log = logger();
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
  r.wall = seconds_since(t0);
  return r;
}

} // namespace liquepipe::app::cases
