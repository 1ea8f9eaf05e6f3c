#include "common/Log.h"

#include <spdlog/sinks/null_sink.h>
#include <spdlog/sinks/stdout_sinks.h>

namespace liquepipe
{

void init_logging(MPI_Comm comm, Verbosity verbosity)
{
  int rank;
  MPI_Comm_rank(comm, &rank);
  spdlog::drop("liquepipe");
  std::shared_ptr<spdlog::logger> log;
  if (rank == 0)
    log = spdlog::stdout_logger_mt("liquepipe");
  else
  {
    log = std::make_shared<spdlog::logger>("liquepipe",
                                           std::make_shared<spdlog::sinks::null_sink_mt>());
    spdlog::register_logger(log);
  }
  log->set_pattern("[%H:%M:%S] %v");
  log->set_level(verbosity == Verbosity::quiet     ? spdlog::level::warn
                 : verbosity == Verbosity::verbose ? spdlog::level::debug
                                                   : spdlog::level::info);
  log->flush_on(spdlog::level::info);
}

std::shared_ptr<spdlog::logger> logger()
{
  auto log = spdlog::get("liquepipe");
  if (!log)
    log = spdlog::default_logger();
  return log;
}

} // namespace liquepipe
