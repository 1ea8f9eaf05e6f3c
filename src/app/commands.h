// liquepipe — the CLI subcommands as library functions (main.cpp only parses).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <mpi.h>

#include "common/Log.h"

namespace liquepipe::app
{

/// Options shared by every subcommand.
struct CommonOptions
{
  std::filesystem::path scene_file;
  std::optional<std::filesystem::path> out_dir; ///< default results/<scene name>
  /// --quiet: warnings and errors only; --verbose: also the solvers'
  /// iteration traces (Newton, ALG2).
  Verbosity verbosity = Verbosity::normal;
  bool quiet() const { return verbosity == Verbosity::quiet; }
  bool plots = true; ///< --no-plots turns the matplotlib step off
  /// --force: mesh domains estimated above meshing::default_max_cells
  bool force = false;
  /// drag --verify: estimate the error of each force from a coarser and a
  /// finer mesh and a sharper regularisation (verify.csv), warning above
  /// verify_tolerance (relative).
  bool verify = false;
  double verify_tolerance = 0.01;
  /// run --restart DIR: continue the run whose results (and checkpoint) are
  /// in DIR, into DIR.
  std::optional<std::filesystem::path> restart_dir;
  /// calibrate --resume: reuse the completed runs of an earlier calibration
  /// into the same folder whose scene is the same.
  bool resume = false;
  /// --stop-after-steps / --stop-after-cases N: raise SIGTERM after N time
  /// steps (run, consolidate) or cases (drag); 0: never (io::stop_after).
  std::int64_t stop_after = 0;
};

/// @brief `liquepipe consolidate SCENE.toml`: 1D re-consolidation (Eqs. 10–14).
/// @return process exit code
int consolidate(MPI_Comm comm, const CommonOptions& options);

/// @brief `liquepipe drag SCENE.toml`: steady Bingham flow around a pipe at
/// prescribed speeds (or Bingham numbers, or regularisation values); drag.csv.
/// @return 0, or 2 if a case did not converge (its row is still written)
int drag(MPI_Comm comm, const CommonOptions& options);

/// @brief `liquepipe run SCENE.toml`: coupled pipe flotation / motion in
/// re-consolidating liquefied sand; pipe.csv, fields.xdmf, plots.
/// @return 0; 2 if a step failed, 3 if the staggered coupling diverged (the
/// steps done are written either way)
int run(MPI_Comm comm, const CommonOptions& options);

/// @brief `liquepipe run SCENE.toml` of a 3D scene (domain.kind = "box"):
/// the pipe dragged through the box at constant depth; forces.csv,
/// force_profile.csv, fields.xdmf, summary.toml. run() hands such scenes
/// over.
/// @return 0; 2 if a step failed (the steps done are written)
int run_box(MPI_Comm comm, const CommonOptions& options);

/// @brief `liquepipe study STUDY.toml`: a base scene of any command with some
/// keys varied (lists, ranges, or a grid); the cases are spread over groups
/// of `group_size` MPI ranks, each written to DIR/case_NNN as if run alone,
/// plus study.csv and comparison plots.
/// @return 0, or 2 if a case failed (the others still run)
int study(MPI_Comm comm, const CommonOptions& options, int group_size);

/// @brief `liquepipe calibrate CALIBRATION.toml`: fit scene parameters (e.g.
/// η0 and A_η) of a `run` scene to a measured curve (a pipe.csv column
/// against time) by bounded Levenberg–Marquardt least squares with
/// finite-difference Jacobians whose runs are spread over groups of
/// `group_size` MPI ranks; fitted values, Jacobian, covariance, confidence
/// intervals and identifiability (summary.toml), fit.csv, calibration.csv.
/// @return 0 if converged, 2 if a run failed, 3 if calibration.max_runs was
/// reached, 128 + signal if interrupted
int calibrate(MPI_Comm comm, const CommonOptions& options, int group_size);

/// @brief `liquepipe pipeline PIPELINE.toml`: a flexible pipe as an
/// Euler–Bernoulli beam over 2D soil sections (each a `run` scene) at
/// stations along it, coupled implicitly per time step; the sections spread
/// over groups of `group_size` MPI ranks; pipeline.csv, profile.csv,
/// steps.csv, section_NNN/, summary.toml (the largest bending strain).
/// @return 0; 2 if a step failed; 128 + signal if interrupted (the steps
/// done are written either way)
int pipeline(MPI_Comm comm, const CommonOptions& options, int group_size);

} // namespace liquepipe::app
