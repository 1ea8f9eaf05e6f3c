// liquepipe — results directories written atomically, signals, plots.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <mpi.h>
#include "common/Log.h"

namespace liquepipe::io
{

/// @brief A results directory filled through a staging folder.
///
/// Files are written to DIR/.incomplete/ and moved into DIR only by commit(),
/// so an interrupted or failed run never leaves a half-written file under its
/// final name and never destroys results of an earlier run. One run at a
/// time per DIR: rank 0 holds an exclusive lock on DIR/.lock for the
/// object's lifetime, and a second run into DIR is refused at construction.
/// Collective.
class ResultsDirectory
{
public:
  /// @brief Create DIR (if needed), lock it and create an empty staging
  /// folder in it. Throws std::runtime_error naming DIR if another run holds it.
  ResultsDirectory(MPI_Comm comm, std::filesystem::path dir);
  ~ResultsDirectory();

  /// @brief Path of `name` inside the staging folder.
  std::filesystem::path staged(const std::string& name) const;

  /// @brief Final path of `name` (valid after commit()).
  std::filesystem::path final_path(const std::string& name) const;

  /// @brief Move every staged file into DIR (replacing older ones). Collective.
  void commit();

  /// The results directory.
  const std::filesystem::path& dir() const { return _dir; }

private:
  MPI_Comm _comm;
  int _rank;
  std::filesystem::path _dir, _staging;
  bool _committed = false;
  int _lock_fd = -1; ///< rank 0: the locked DIR/.lock
  void release_lock();
};

/// @brief Catch SIGINT and SIGTERM from now on: instead of dying, the process
/// records the signal, and the command's loop stops at its next check
/// (stop_requested), writes and commits what it has done, and exits
/// non-zero. Further signals within `window` seconds of the first count as
/// the same request (coreutils' timeout signals the process and its group,
/// mpirun forwards one to every rank, a scheduler may send two); one after
/// the window means the user insists and ends the process at once, with the
/// signal's default action.
void catch_interrupts(double window = 2.0);

/// @brief Forget a caught signal (for tests of the handler).
void forget_interrupt();

/// @brief A command interrupted before it has anything to write (in its
/// set-up): run_command reports it and exits with 128 + the signal.
class Interrupted : public std::runtime_error
{
public:
  Interrupted(int signal, const std::string& what)
      : std::runtime_error(what), _signal(signal)
  {
  }
  int signal() const { return _signal; }

private:
  int _signal;
};

/// @brief In a long loop of a command's set-up: throw Interrupted (naming
/// `during`) if SIGINT/SIGTERM was caught on any rank. Collective.
void throw_if_interrupted(MPI_Comm comm, const std::string& during);

/// @brief The signal caught on any rank (SIGINT, SIGTERM), or 0. Collective
/// (one reduction), so that all ranks stop at the same step.
int stop_requested(MPI_Comm comm);

/// @brief Stop after `units` units of work (time steps of `run` and
/// `consolidate`, cases of `drag`; 0: never): the `units`-th call of
/// work_unit_done() raises SIGTERM in this process, which then stops exactly
/// as if the signal had come from outside (--stop-after-steps,
/// --stop-after-cases). Every rank counts the same units, so all ranks stop
/// after the same one. For tests that must interrupt a run at a known
/// point whatever the machine's speed, and for scripted runs.
void stop_after(std::int64_t units);

/// @brief One unit of work is done (see stop_after).
/// @pre catch_interrupts() was called
void work_unit_done();

/// @brief "SIGINT", "SIGTERM" or "signal N".
std::string signal_name(int signal);

/// @brief Write `text` to `file` on rank 0.
void write_text(MPI_Comm comm, const std::filesystem::path& file,
                const std::string& text);

/// @brief The folder holding the Python package liquepipe_tools: the
/// environment's LIQUEPIPE_SCRIPTS_DIR, else <prefix>/share/liquepipe/scripts
/// next to an installed program, else the source tree's scripts/.
std::filesystem::path scripts_dir();

/// @brief Draw a results folder's plots on rank 0: `python3 -m
/// liquepipe_tools.plot KIND DIR` with Debian's python3 (kinds:
/// consolidation, drag, flotation, dragging, study, calibration, box). Returns
/// false, with a warning, when python3/matplotlib or the package is
/// unavailable; the results are never touched by a failed plot.
bool run_plot(MPI_Comm comm, const std::string& kind, const std::filesystem::path& dir,
              bool quiet);

} // namespace liquepipe::io
