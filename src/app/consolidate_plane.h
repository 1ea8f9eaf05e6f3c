// liquepipe — `consolidate` for consolidation.model = "plane".
#pragma once

#include "app/commands.h"
#include "format/Results.h"
#include "scene/PlaneConsolidationScene.h"
#include "scene/Scene.h"

#include <filesystem>
#include <string>

namespace liquepipe::app
{
/// What a command's driver holds from the start: the communicator, the
/// options, the scene (read and validated in the constructor) and the
/// results folder.
struct SceneCommand
{
  SceneCommand(MPI_Comm comm, const CommonOptions& options, io::Scene scene)
      : _comm(comm), _options(options), _scene(std::move(scene))
  {
  }
  MPI_Comm _comm;
  const CommonOptions& _options;
  io::Scene _scene;
  std::string _name;
  std::filesystem::path _dir;
};

/// @brief The plane (2D) re-consolidation around a pipe held in place, for
/// a scene already read and validated (io::read_consolidate).
/// @param[in] name the scene's name
/// @param[in] spec what the scene asks for
/// @return process exit code (0; 2 if the time stepping failed)
int consolidate_plane(MPI_Comm comm, const CommonOptions& options, io::Scene scene,
                      const std::string& name, io::PlaneConsolidationSpec spec);

/// @brief The order both consolidation commands run in: open the results
/// folder, catch SIGINT/SIGTERM (they stop after the step in progress), step
/// to the end time (or full re-consolidation), write and commit.
template <typename Command>
int open_loop_finish(Command& command)
{
  command.open_results();
  io::catch_interrupts();
  command.loop();
  return command.finish();
}
} // namespace liquepipe::app
