#include "format/Results.h"

#include <cerrno>
#include <csignal>
#include <ctime>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>
#include <spawn.h>
#include <sys/wait.h>
#include <stdexcept>
#include <system_error>

#ifndef LIQUEPIPE_SCRIPTS_DIR
#define LIQUEPIPE_SCRIPTS_DIR "scripts"
#endif
#ifndef LIQUEPIPE_INSTALL_SCRIPTS_DIR
#define LIQUEPIPE_INSTALL_SCRIPTS_DIR "share/liquepipe/scripts"
#endif

extern char** environ;

namespace fs = std::filesystem;

namespace liquepipe::io
{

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

namespace
{
volatile std::sig_atomic_t caught_signal = 0;
// When the first signal came (CLOCK_MONOTONIC, read in the handler:
// clock_gettime is async-signal-safe), and the window after it.
volatile std::sig_atomic_t first_sec = 0;
volatile std::sig_atomic_t first_nsec = 0;
double repeat_window = 2.0;

extern "C" void on_interrupt(int sig)
{
  timespec now;
  clock_gettime(CLOCK_MONOTONIC, &now);
  if (caught_signal == 0)
  {
    caught_signal = sig;
    first_sec = static_cast<std::sig_atomic_t>(now.tv_sec);
    first_nsec = static_cast<std::sig_atomic_t>(now.tv_nsec);
    return;
  }
  // Within the window: the same request again (coreutils' timeout signals
  // the process and its group, mpirun forwards to every rank, a scheduler
  // may repeat itself): the clean stop already under way stands.
  const double since = double(now.tv_sec - first_sec) + 1e-9 * double(now.tv_nsec - first_nsec);
  if (since < repeat_window)
    return;
  // Later: the user insists; die with the default action.
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}
} // namespace

void catch_interrupts(double window)
{
  repeat_window = window;
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
}

void forget_interrupt() { caught_signal = 0; }

int stop_requested(MPI_Comm comm)
{
  int sig = caught_signal;
  MPI_Allreduce(MPI_IN_PLACE, &sig, 1, MPI_INT, MPI_MAX, comm);
  return sig;
}

void throw_if_interrupted(MPI_Comm comm, const std::string& during)
{
  if (const int sig = stop_requested(comm))
    throw Interrupted(sig, "interrupted by " + signal_name(sig) + " while " + during
                               + ", before any result: nothing written (the results folder "
                                 "keeps what it had)");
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

fs::path scripts_dir()
{
  if (const char* env = std::getenv("LIQUEPIPE_SCRIPTS_DIR"))
    return env;
  // Installed: <prefix>/bin/liquepipe and <prefix>/share/liquepipe/scripts.
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec)
  {
    const fs::path installed = exe.parent_path().parent_path() / LIQUEPIPE_INSTALL_SCRIPTS_DIR;
    if (fs::exists(installed / "liquepipe_tools"))
      return installed;
  }
  // A build tree: the source's scripts.
  return LIQUEPIPE_SCRIPTS_DIR;
}

bool run_plot(MPI_Comm comm, const std::string& kind, const fs::path& dir, bool quiet)
{
  int rank;
  MPI_Comm_rank(comm, &rank);
  int ok = 0;
  if (rank == 0)
  {
    const fs::path scripts = scripts_dir();
    // Debian's python3 has matplotlib; another python3 first on PATH may not.
    const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    if (!fs::exists(scripts / "liquepipe_tools" / "plot.py"))
      logger()->warn("plots skipped: {} has no liquepipe_tools (set LIQUEPIPE_SCRIPTS_DIR to "
                     "the folder that holds it)",
                     scripts.string());
    else
    {
      // python3 -m liquepipe_tools.plot KIND DIR, the package found on
      // PYTHONPATH; argv, not a shell: any folder name is safe.
      const std::string pythonpath
          = "PYTHONPATH=" + scripts.string()
            + (std::getenv("PYTHONPATH") ? ":" + std::string(std::getenv("PYTHONPATH")) : "");
      std::vector<std::string> args = {python, "-m", "liquepipe_tools.plot", kind, dir.string()};
      logger()->debug("plots: {} -m liquepipe_tools.plot {} {} ({})", python, kind, dir.string(),
                      pythonpath);
      std::vector<char*> argv;
      for (auto& a : args)
        argv.push_back(a.data());
      argv.push_back(nullptr);
      std::vector<std::string> envs = {pythonpath, "MPLBACKEND=Agg"};
      for (char** e = environ; *e; ++e)
        if (std::strncmp(*e, "PYTHONPATH=", 11) != 0)
          envs.push_back(*e);
      std::vector<char*> envp;
      for (auto& e : envs)
        envp.push_back(e.data());
      envp.push_back(nullptr);
      posix_spawn_file_actions_t actions;
      posix_spawn_file_actions_init(&actions);
      if (quiet)
        posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
      pid_t pid;
      int status = 0;
      ok = posix_spawnp(&pid, python.c_str(), &actions, nullptr, argv.data(), envp.data()) == 0
           and waitpid(pid, &status, 0) == pid and WIFEXITED(status)
           and WEXITSTATUS(status) == 0;
      posix_spawn_file_actions_destroy(&actions);
      if (!ok)
        logger()->warn("plots skipped: '{} -m liquepipe_tools.plot {} {}' failed (is "
                       "python3-matplotlib installed? scripts/setup.sh installs it)",
                       python, kind, dir.string());
    }
  }
  MPI_Bcast(&ok, 1, MPI_INT, 0, comm);
  return ok;
}

} // namespace liquepipe::io
