// liquepipe — command line entry point: parses the arguments (CLI11), sets
// up the process (MPI singleton transports, library threads, PETSc) and
// dispatches to the subcommands in commands.h; all physics lives in the
// libraries.
#include "app/commands.h"

#include "common/Reproducibility.h"
#include "format/Results.h"
#include "meshing/PipeMeshes.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>

#include <CLI/CLI.hpp>
#include <dolfinx/common/log.h>
#include <petscsys.h>

#ifndef LIQUEPIPE_VERSION
#define LIQUEPIPE_VERSION "unknown"
#endif

namespace
{
using liquepipe::app::CommonOptions;

/// The command line: every subcommand with its options into `opts`.
struct Cli
{
  CLI::App app{"liquepipe: buried pipelines in liquefied, re-consolidating sand "
               "(SI units throughout)"};
  CommonOptions opts;
  int group_size = 1;
  std::function<int(MPI_Comm)> command; ///< the chosen subcommand

  Cli();

private:
  CLI::App* subcommand(const std::string& name, const std::string& help,
                       std::function<int(MPI_Comm)> body, const std::string& what = "scene",
                       const std::string& file_help = "scene file (TOML)");
  void add_group_size(CLI::App* sub, const std::string& per);
  void add_stop_after(CLI::App* sub, const std::string& unit);
  void add_verify(CLI::App* sub, const std::string& help);
};

/// A subcommand with the options every one has; `what` names the file.
CLI::App* Cli::subcommand(const std::string& name, const std::string& help,
                          std::function<int(MPI_Comm)> body, const std::string& what,
                          const std::string& file_help)
{
  CLI::App* sub = app.add_subcommand(name, help);
  sub->add_option(what, opts.scene_file, file_help)->required();
  sub->add_option("--out", opts.out_dir, "results directory (default results/<" + what + " name>)");
  auto* quiet
      = sub->add_flag("--quiet", [this](std::int64_t) { opts.verbosity = liquepipe::Verbosity::quiet; },
                      "only warnings and errors");
  sub->add_flag("--verbose",
                [this](std::int64_t) { opts.verbosity = liquepipe::Verbosity::verbose; },
                "also the solvers' iteration traces (Newton, ALG2, interior point)")
      ->excludes(quiet);
  sub->add_flag("--no-plots", [this](std::int64_t) { opts.plots = false; },
                "skip the matplotlib plots");
  sub->add_flag("--force", opts.force,
                "mesh a domain estimated above 250 000 cells (~1.1e6 unknowns) anyway");
  sub->callback([this, body] { command = body; });
  return sub;
}

void Cli::add_group_size(CLI::App* sub, const std::string& per)
{
  sub->add_option("--group-size", group_size,
                  "MPI ranks per " + per + " (default 1: as many " + per + "s at once as ranks)")
      ->check(CLI::Range(1, 1 << 20));
}

/// Interrupting at a known point, whatever the machine's speed (tests).
void Cli::add_stop_after(CLI::App* sub, const std::string& unit)
{
  sub->add_option("--stop-after-" + unit, opts.stop_after,
                  "raise SIGTERM in the process after N " + unit
                      + ": it stops as if interrupted (results and, for run, a checkpoint "
                        "committed; exit 143)")
      ->check(CLI::Range(std::int64_t(1), std::int64_t(1) << 40))
      ->type_name("N");
}

/// A number option must be finite: CLI11's Range lets NaN through (every
/// comparison with NaN is false).
const CLI::Validator finite_number(
    [](std::string& value) -> std::string
    {
      char* end = nullptr;
      const double x = std::strtod(value.c_str(), &end);
      return end != value.c_str() and !std::isfinite(x)
                 ? "Value " + value + " is not a finite number"
                 : std::string();
    },
    "FINITE");

void Cli::add_verify(CLI::App* sub, const std::string& help)
{
  auto* verify = sub->add_flag("--verify", opts.verify, help);
  sub->add_option("--verify-tolerance", opts.verify_tolerance,
                  "with --verify: warn when the estimated relative error exceeds this (default "
                  "0.01)")
      ->check(finite_number)
      ->check(CLI::Range(1e-6, 1.0))
      ->needs(verify);
}

Cli::Cli()
{
  app.require_subcommand(0, 1);
  app.set_version_flag("--version", std::string("liquepipe ") + LIQUEPIPE_VERSION);
  namespace a = liquepipe::app;
  auto* consolidate = subcommand(
      "consolidate", "1D post-liquefaction re-consolidation (paper Eqs. 10-14)",
      [this](MPI_Comm c) { return a::consolidate(c, opts); });
  add_stop_after(consolidate, "steps");
  auto* drag = subcommand("drag", "steady Bingham flow around a pipe moving at prescribed speeds",
                          [this](MPI_Comm c) { return a::drag(c, opts); });
  add_stop_after(drag, "cases");
  add_verify(drag, "estimate each force's error: reruns on a coarser and a finer mesh and (regularised methods) with "
                   "a 3x sharper regularisation (verify.csv)");
  auto* run = subcommand("run",
                         "a rigid pipe in re-consolidating liquefied sand over time: free to "
                         "float or sink (Eq. 9) or dragged at a prescribed velocity (Bingham "
                         "flow; ALE or fixed mesh)",
                         [this](MPI_Comm c) { return a::run(c, opts); });
  add_stop_after(run, "steps");
  add_verify(run, "estimate the error of the result (w at the end, or the final drag force): "
                  "reruns on a finer mesh and with a 3x sharper regularisation (verify.csv)");
  run->add_option("--restart", opts.restart_dir,
                  "continue the stopped, interrupted or finished run in DIR from its last "
                  "checkpoint (written at every output time), into DIR; the scene must be the "
                  "run's own, time.end_time may be larger")
      ->type_name("DIR");
  auto* study = subcommand(
      "study", "a parameter study: one base scene with some keys varied, the cases spread over "
               "groups of MPI ranks (study.csv, plots)",
      [this](MPI_Comm c) { return a::study(c, opts, group_size); }, "study", "study file (TOML)");
  add_group_size(study, "case");
  auto* calibrate = subcommand(
      "calibrate", "fit scene parameters (e.g. eta0, A_eta) to a measured w(t) or F(t) curve: "
                   "least squares over runs spread across MPI rank groups",
      [this](MPI_Comm c) { return a::calibrate(c, opts, group_size); }, "calibration",
      "calibration file (TOML)");
  calibrate->add_flag("--resume", opts.resume,
                      "reuse the completed runs of an earlier (interrupted, or max_runs) "
                      "calibration into the same folder: it retraces its path with the same "
                      "number of rank groups");
  add_group_size(calibrate, "run");
  auto* pipeline = subcommand(
      "pipeline", "a flexible pipeline: an Euler-Bernoulli beam over 2D soil sections (each a "
                  "run scene), the sections spread over groups of MPI ranks",
      [this](MPI_Comm c) { return a::pipeline(c, opts, group_size); }, "pipeline",
      "pipeline file (TOML)");
  add_group_size(pipeline, "section");
  add_stop_after(pipeline, "steps");
}

/// Open MPI 4.1's singleton start (a process not launched by mpirun) costs
/// more than many a short scene's solve; isolated, with the shared-memory
/// transports only, it costs little. Only for singletons: processes started by mpirun,
/// srun or another PMI launcher (multi-node runs need other transports) keep
/// their settings, and so does anything the user sets.
void fast_singleton_start()
{
  bool launched = false;
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMIX_NAMESPACE", "PMI_RANK",
                        "PMI_SIZE", "SLURM_PROCID"})
    launched = launched or std::getenv(v);
  if (launched)
    return;
  setenv("OMPI_MCA_ess_singleton_isolated", "1", 0);
  setenv("OMPI_MCA_pml", "ob1", 0);
  setenv("OMPI_MCA_btl", "self,vader", 0);
}

/// The subcommand on MPI_COMM_WORLD; an exception is reported once (every
/// rank reads the same scene and fails the same way).
int run_command(const Cli& cli)
{
  MPI_Comm comm = MPI_COMM_WORLD;
  int rank;
  MPI_Comm_rank(comm, &rank);
  liquepipe::init_logging(comm, cli.opts.verbosity);
  liquepipe::io::stop_after(cli.opts.stop_after);
  try
  {
    return cli.command(comm);
  }
  catch (const liquepipe::io::Interrupted& e)
  {
    if (rank == 0)
      std::fprintf(stderr, "liquepipe: %s\n", e.what());
    return 128 + e.signal();
  }
  catch (const std::exception& e)
  {
    if (rank == 0)
      std::fprintf(stderr, "liquepipe: error: %s\n", e.what());
    return 1;
  }
}
} // namespace

int main(int argc, char* argv[])
{
  Cli cli;
  try
  {
    cli.app.parse(argc, argv);
  }
  catch (const CLI::ParseError& e)
  {
    return cli.app.exit(e);
  }
  if (!cli.command)
  {
    std::fprintf(stderr, "%s", cli.app.help().c_str());
    return 1;
  }
  if (cli.opts.force)
    liquepipe::meshing::set_max_cells(std::numeric_limits<double>::infinity());
  fast_singleton_start();
  // Same input, same numbers: the BLAS inside MUMPS on one thread unless
  // LIQUEPIPE_BLAS_THREADS says otherwise (README, "Reproducibility").
  try
  {
    liquepipe::pin_library_threads();
  }
  catch (const std::exception& e)
  {
    std::fprintf(stderr, "liquepipe: error: %s\n", e.what());
    return 1;
  }
  // dolfinx's own logging (loguru) stays at warnings; PETSc gets no options
  // from the command line (CLI11 owns it) but reads PETSC_OPTIONS.
  int fake_argc = 1;
  char** fake_argv = argv;
  dolfinx::init_logging(fake_argc, fake_argv);
  if (const PetscErrorCode ierr = PetscInitialize(&fake_argc, &fake_argv, nullptr, nullptr))
  {
    std::fprintf(stderr, "liquepipe: error: PETSc failed to initialise (PetscInitialize "
                         "returned %d); check PETSC_OPTIONS and the MPI installation\n",
                 int(ierr));
    return 1;
  }
  const int code = run_command(cli); // (scoped before PetscFinalize)
  if (const PetscErrorCode ierr = PetscFinalize())
  {
    std::fprintf(stderr, "liquepipe: error: PetscFinalize returned %d\n", int(ierr));
    return code == 0 ? 1 : code;
  }
  return code;
}
