#include "Results.h"

#include <cerrno>
#include <charconv>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>
#include <spdlog/sinks/null_sink.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <stdexcept>
#include <system_error>

#ifndef LIQUEPIPE_SCRIPTS_DIR
#define LIQUEPIPE_SCRIPTS_DIR "scripts"
#endif

namespace fs = std::filesystem;

namespace liquepipe::io
{

void init_logging(MPI_Comm comm, bool quiet)
{
  int rank;
  MPI_Comm_rank(comm, &rank);
  spdlog::drop("liquepipe");
  std::shared_ptr<spdlog::logger> log;
  if (rank == 0)
    log = spdlog::stdout_logger_mt("liquepipe");
  else
    log = std::make_shared<spdlog::logger>(
        "liquepipe", std::make_shared<spdlog::sinks::null_sink_mt>());
  if (rank != 0)
    spdlog::register_logger(log);
  log->set_pattern("[%H:%M:%S] %v");
  log->set_level(quiet ? spdlog::level::warn : spdlog::level::info);
  log->flush_on(spdlog::level::info);
}

std::shared_ptr<spdlog::logger> logger()
{
  auto log = spdlog::get("liquepipe");
  if (!log)
    log = spdlog::default_logger();
  return log;
}

ResultsDirectory::ResultsDirectory(MPI_Comm comm, fs::path dir)
    : _comm(comm), _dir(std::move(dir)), _staging(_dir / ".incomplete")
{
  MPI_Comm_rank(comm, &_rank);
  int ok = 1;
  std::string msg;
  if (_rank == 0)
  {
    std::error_code ec;
    fs::create_directories(_dir, ec);
    if (!ec)
    {
      // One run per results directory: an exclusive lock on DIR/.lock, held
      // until this object goes (the kernel drops it if the process dies, so
      // a killed run leaves no stale lock). A second run into DIR would
      // otherwise empty the first one's staging folder.
      const fs::path lock = _dir / ".lock";
      _lock_fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
      if (_lock_fd < 0)
      {
        ok = 0;
        msg = "cannot create '" + lock.string() + "': " + std::strerror(errno);
      }
      else if (::flock(_lock_fd, LOCK_EX | LOCK_NB) != 0)
      {
        ok = -1;
        char owner[64] = {0};
        const ssize_t n = ::pread(_lock_fd, owner, sizeof owner - 1, 0);
        msg = "results directory '" + _dir.string()
              + "' is in use by another liquepipe run"
              + (n > 0 ? " (pid " + std::string(owner, std::strcspn(owner, "\n")) + ")"
                       : std::string())
              + ": wait for it to finish, or choose another --out DIR";
        ::close(_lock_fd);
        _lock_fd = -1;
      }
      else
      {
        const std::string pid = std::to_string(::getpid()) + "\n";
        if (::ftruncate(_lock_fd, 0) == 0)
          (void)!::pwrite(_lock_fd, pid.data(), pid.size(), 0);
        fs::remove_all(_staging, ec);
        fs::create_directories(_staging, ec);
      }
    }
    if (ec and ok == 1)
    {
      ok = 0;
      msg = ec.message();
    }
  }
  MPI_Bcast(&ok, 1, MPI_INT, 0, comm);
  if (ok != 1)
  {
    int n = msg.size();
    MPI_Bcast(&n, 1, MPI_INT, 0, comm);
    msg.resize(n);
    MPI_Bcast(msg.data(), n, MPI_CHAR, 0, comm);
    release_lock();
    if (ok == -1)
      throw std::runtime_error(msg);
    throw std::runtime_error("cannot create the results directory '"
                             + _staging.string() + "': " + msg
                             + " (choose another --out DIR)");
  }
}

void ResultsDirectory::release_lock()
{
  if (_lock_fd < 0)
    return;
  std::error_code ec;
  fs::remove(_dir / ".lock", ec);
  ::close(_lock_fd); // drops the lock
  _lock_fd = -1;
}

ResultsDirectory::~ResultsDirectory()
{
  if (!_committed and _rank == 0)
    logger()->warn("run incomplete: partial results are in {} (earlier "
                   "results in {} are untouched)",
                   _staging.string(), _dir.string());
  release_lock();
}

fs::path ResultsDirectory::staged(const std::string& name) const
{
  return _staging / name;
}

fs::path ResultsDirectory::final_path(const std::string& name) const
{
  return _dir / name;
}

void ResultsDirectory::commit()
{
  MPI_Barrier(_comm);
  if (_rank == 0)
  {
    for (auto& entry : fs::directory_iterator(_staging))
    {
      fs::path target = _dir / entry.path().filename();
      std::error_code ec;
      if (fs::is_directory(target))
        fs::remove_all(target, ec);
      fs::rename(entry.path(), target);
    }
    fs::remove(_staging);
  }
  _committed = true;
  MPI_Barrier(_comm);
}

CsvWriter::CsvWriter(MPI_Comm comm, const fs::path& file,
                     const std::vector<std::string>& columns)
    : _ncols(columns.size())
{
  int rank;
  MPI_Comm_rank(comm, &rank);
  if (rank != 0)
    return;
  _f = std::fopen(file.c_str(), "w");
  if (!_f)
    throw std::runtime_error("cannot write '" + file.string() + "'");
  for (std::size_t i = 0; i < columns.size(); ++i)
    std::fprintf(_f, "%s%s", i ? "," : "", columns[i].c_str());
  std::fprintf(_f, "\n");
}

CsvWriter::~CsvWriter()
{
  if (_f)
    std::fclose(_f);
}

void CsvWriter::row(const std::vector<double>& values)
{
  if (!_f)
    return;
  if (values.size() != _ncols)
    throw std::logic_error("CsvWriter: row size does not match the header");
  // The shortest text that reads back as the same double: tables are exact
  // (two runs are the same run only if their files are the same bytes) and
  // no longer than they need to be (0.1, not 0.100000000000).
  std::string line;
  char buffer[32];
  for (std::size_t i = 0; i < values.size(); ++i)
  {
    if (i)
      line += ',';
    auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), values[i]);
    line.append(buffer, end);
  }
  line += '\n';
  std::fputs(line.c_str(), _f);
  std::fflush(_f);
}

void CsvWriter::raw_line(const std::string& line)
{
  if (!_f)
    return;
  std::fprintf(_f, "%s\n", line.c_str());
  std::fflush(_f);
}

namespace
{
volatile std::sig_atomic_t caught_signal = 0;

extern "C" void on_interrupt(int sig)
{
  // A second signal: the user insists; die with the default action.
  if (caught_signal == sig)
  {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  caught_signal = sig;
}
} // namespace

void catch_interrupts()
{
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
}

int stop_requested(MPI_Comm comm)
{
  int sig = caught_signal;
  MPI_Allreduce(MPI_IN_PLACE, &sig, 1, MPI_INT, MPI_MAX, comm);
  return sig;
}

namespace
{
std::int64_t units_before_stop = 0, units_done = 0;
} // namespace

void stop_after(std::int64_t units)
{
  units_before_stop = units;
  units_done = 0;
}

void work_unit_done()
{
  if (units_before_stop > 0 and ++units_done == units_before_stop)
    std::raise(SIGTERM);
}

std::string signal_name(int sig)
{
  return sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "signal " + std::to_string(sig);
}

void write_text(MPI_Comm comm, const fs::path& file, const std::string& text)
{
  int rank;
  MPI_Comm_rank(comm, &rank);
  if (rank != 0)
    return;
  std::FILE* f = std::fopen(file.c_str(), "w");
  if (!f)
    throw std::runtime_error("cannot write '" + file.string() + "'");
  std::fputs(text.c_str(), f);
  std::fclose(f);
}

bool run_plot_script(MPI_Comm comm, const std::string& script,
                     const fs::path& dir, bool quiet)
{
  int rank;
  MPI_Comm_rank(comm, &rank);
  int ok = 0;
  if (rank == 0)
  {
    const char* env = std::getenv("LIQUEPIPE_SCRIPTS_DIR");
    fs::path path = fs::path(env ? env : LIQUEPIPE_SCRIPTS_DIR) / script;
    // Debian's python3 has matplotlib; another python3 first on PATH may not.
    std::string python
        = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    if (!fs::exists(path))
      logger()->warn("plots skipped: {} not found (set LIQUEPIPE_SCRIPTS_DIR)",
                     path.string());
    else
    {
      std::string cmd = python + " '" + path.string() + "' '" + dir.string()
                        + "'" + (quiet ? " > /dev/null" : "");
      ok = std::system(cmd.c_str()) == 0;
      if (!ok)
        logger()->warn("plots skipped: '{}' failed (is python3-matplotlib "
                       "installed? scripts/setup.sh installs it)",
                       cmd);
    }
  }
  MPI_Bcast(&ok, 1, MPI_INT, 0, comm);
  return ok;
}

} // namespace liquepipe::io
