// liquepipe — case scenes checked and run as the commands would run them:
// shared by `study` and `calibrate` (which spread them over rank groups,
// calibration/ModelRuns).
#pragma once

#include "app/commands.h"

#include <filesystem>
#include <string>

#include <mpi.h>

namespace liquepipe::app::cases
{

/// @brief Reject a scene the command would refuse (unknown keys with a
/// did-you-mean, out-of-range values), without running it: read by the
/// command's own reader (io::read_run, io::read_consolidate, io::read_drag).
/// @param[in] command "run", "drag" or "consolidate"
/// @param[in] text the scene (TOML)
/// @param[in] name the file name used in error messages
void check_scene(const std::string& command, const std::string& text,
                 const std::string& name);

/// What one case run gave.
struct CaseResult
{
  int code = 0;        ///< the command's exit code (1 for an exception)
  double wall = 0;     ///< [s]
  std::string error;   ///< the exception's message, if any
};

/// @brief Run one case scene as `liquepipe COMMAND input --out case_dir`
/// would, quietly (its log kept to warnings, no plots, no --verify,
/// no restart). Collective on `group`; rank 0 of `group` writes `input`.
CaseResult run_case(MPI_Comm group, const std::string& command, const std::string& text,
                    const std::filesystem::path& input, const std::filesystem::path& case_dir,
                    const CommonOptions& options);

} // namespace liquepipe::app::cases
