// liquepipe — results directories written atomically, CSV tables, logging.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <mpi.h>
#include <spdlog/spdlog.h>

namespace liquepipe::io
{

/// @brief Set up the "liquepipe" spdlog logger: rank 0 logs to stdout, other
/// ranks are silent; `quiet` keeps only warnings and errors.
void init_logging(MPI_Comm comm, bool quiet);

/// @brief The project logger (valid after init_logging).
std::shared_ptr<spdlog::logger> logger();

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

/// @brief A CSV table written row by row (rank 0 only; other ranks no-op).
class CsvWriter
{
public:
  CsvWriter(MPI_Comm comm, const std::filesystem::path& file,
            const std::vector<std::string>& columns);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  /// @brief Append a row; size must match the header.
  void row(const std::vector<double>& values);
  /// @brief Append a line as it is (rows of an earlier run, copied verbatim).
  void raw_line(const std::string& line);

private:
  std::FILE* _f = nullptr;
  std::size_t _ncols;
};

/// @brief Catch SIGINT and SIGTERM from now on: instead of dying, the process
/// records the signal, and the command's loop stops at its next check
/// (stop_requested), writes and commits what it has done, and exits
/// non-zero. A second signal of the same kind ends the process at once.
void catch_interrupts();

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

/// @brief Run a plotting script with Debian's python3 (rank 0). Returns false,
/// with a warning, when python3/matplotlib or the script is unavailable.
bool run_plot_script(MPI_Comm comm, const std::string& script,
                     const std::filesystem::path& dir, bool quiet);

} // namespace liquepipe::io
