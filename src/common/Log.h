// liquepipe — one logger for every module: rank 0 of the command's
// communicator writes to stdout, the others are silent.
#pragma once

#include <memory>

#include <mpi.h>
#include <spdlog/spdlog.h>

namespace liquepipe
{

/// How much a command says: `quiet` warnings and errors only, `normal`
/// progress lines, `verbose` also the solvers' iteration traces (Newton,
/// ALG2: spdlog's debug level).
enum class Verbosity
{
  quiet,
  normal,
  verbose
};

/// @brief Set up the "liquepipe" spdlog logger on `comm`: rank 0 logs to
/// stdout, the other ranks to nowhere. Collective only in the sense that
/// every rank must call it.
void init_logging(MPI_Comm comm, Verbosity verbosity);

/// @brief The project logger (spdlog's default logger before init_logging).
std::shared_ptr<spdlog::logger> logger();

} // namespace liquepipe
