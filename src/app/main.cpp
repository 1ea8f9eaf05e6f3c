// liquepipe — command line entry point. Parses arguments and dispatches to the
// subcommands in commands.h; all physics lives in the library.
#include "commands.h"

#include "../io/Results.h"
#include "../io/Scene.h"
#include "../common/Reproducibility.h"
#include "../../meshing/PipeMeshes.h"

#include <limits>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <dolfinx/common/log.h>
#include <petscsys.h>

int main(int argc, char* argv[])
{
  CLI::App cli{"liquepipe: buried pipelines in liquefied, re-consolidating "
               "sand (SI units throughout)"};
  cli.require_subcommand(1);
  liquepipe::app::CommonOptions opts;
  // Options every subcommand has; `what` names the positional file.
  auto add_common = [&opts](CLI::App* sub, const std::string& what = "scene",
                            const std::string& file_help = "scene file (TOML)")
  {
    sub->add_option(what, opts.scene_file, file_help)->required();
    sub->add_option("--out", opts.out_dir,
                    "results directory (default results/<" + what + " name>)");
    sub->add_flag("--quiet", opts.quiet, "only warnings and errors");
    sub->add_flag("--no-plots", [&opts](std::int64_t) { opts.plots = false; },
                  "skip the matplotlib plots");
    sub->add_flag("--force", opts.force,
                  "mesh a domain estimated above 250 000 cells (~1.1e6 unknowns) "
                  "anyway");
  };
  int group_size = 1;
  auto add_group_size = [&group_size](CLI::App* sub, const std::string& per)
  {
    sub->add_option("--group-size", group_size,
                    "MPI ranks per " + per + " (default 1: as many " + per
                        + "s at once as ranks)")
        ->check(CLI::Range(1, 1 << 20));
  };

  // Interrupting at a known point, whatever the machine's speed (tests).
  auto add_stop_after = [&opts](CLI::App* sub, const std::string& unit)
  {
    sub->add_option("--stop-after-" + unit, opts.stop_after,
                    "raise SIGTERM in the process after N " + unit
                        + ": it stops as if interrupted (results and, for run, a "
                          "checkpoint committed; exit 143)")
        ->check(CLI::Range(std::int64_t(1), std::int64_t(1) << 40))
        ->type_name("N");
  };

  auto* consolidate = cli.add_subcommand(
      "consolidate", "1D post-liquefaction re-consolidation (paper Eqs. 10-14)");
  add_common(consolidate);
  add_stop_after(consolidate, "steps");
  auto* drag = cli.add_subcommand(
      "drag", "steady Bingham flow around a pipe moving at prescribed speeds");
  add_common(drag);
  add_stop_after(drag, "cases");
  drag->add_flag("--verify", opts.verify,
                 "estimate each force's error: reruns on a coarser and a finer "
                 "mesh and with a 3x sharper regularisation (verify.csv)");
  drag->add_option("--verify-tolerance", opts.verify_tolerance,
                   "warn when the estimated relative error exceeds this "
                   "(default 0.01)")
      ->check(CLI::Range(1e-6, 1.0));
  auto* run = cli.add_subcommand(
      "run", "coupled pipe flotation in re-consolidating liquefied sand "
             "(rigid pipe, Bingham flow, ALE mesh)");
  add_common(run);
  add_stop_after(run, "steps");
  run->add_flag("--verify", opts.verify,
                "estimate the error of the result (w at the end, or the final drag "
                "force): reruns on a finer mesh and with a 3x sharper regularisation "
                "(verify.csv)");
  run->add_option("--verify-tolerance", opts.verify_tolerance,
                  "warn when the estimated relative error exceeds this (default 0.01)")
      ->check(CLI::Range(1e-6, 1.0));
  run->add_option("--restart", opts.restart_dir,
                  "continue the stopped, interrupted or finished run in DIR from its "
                  "last checkpoint (written at every output time), into DIR; the "
                  "scene must be the run's own, time.end_time may be larger")
      ->type_name("DIR");

  auto* study = cli.add_subcommand(
      "study", "a parameter study: one base scene with some keys varied, the cases "
               "spread over groups of MPI ranks (study.csv, plots)");
  add_common(study, "study", "study file (TOML)");
  add_group_size(study, "case");

  auto* calibrate = cli.add_subcommand(
      "calibrate", "fit scene parameters (e.g. eta0, A_eta) to a measured w(t) or F(t) "
                   "curve: least squares over runs spread across MPI rank groups");
  add_common(calibrate, "calibration", "calibration file (TOML)");
  calibrate->add_flag("--resume", opts.resume,
                      "reuse the completed runs of an earlier (interrupted, or max_runs) "
                      "calibration into the same folder: it retraces its path with the same "
                      "number of rank groups");
  add_group_size(calibrate, "run");

  try
  {
    cli.parse(argc, argv);
  }
  catch (const CLI::ParseError& e)
  {
    return cli.exit(e);
  }
  if (opts.force)
    liquepipe::meshing::set_max_cells(std::numeric_limits<double>::infinity());

  // Open MPI 4.1's singleton start (a process not launched by mpirun) costs
  // about 0.36 s; isolated, with the shared-memory transports only, it takes
  // 0.05 s (measured here). Only for singletons: processes started by
  // mpirun, srun or another PMI launcher (multi-node runs need other
  // transports) keep their settings, and so does anything the user sets.
  bool launched = false;
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMIX_NAMESPACE",
                        "PMI_RANK", "PMI_SIZE", "SLURM_PROCID"})
    launched = launched or std::getenv(v);
  if (!launched)
  {
    setenv("OMPI_MCA_ess_singleton_isolated", "1", 0);
    setenv("OMPI_MCA_pml", "ob1", 0);
    setenv("OMPI_MCA_btl", "self,vader", 0);
  }

  // Same input, same numbers: the BLAS inside MUMPS on one thread unless
  // LIQUEPIPE_BLAS_THREADS says otherwise (OPENBLAS_NUM_THREADS is
  // overridden; README, "Reproducibility").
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
  int code = 1;
  {
    MPI_Comm comm = MPI_COMM_WORLD;
    int rank;
    MPI_Comm_rank(comm, &rank);
    liquepipe::io::init_logging(comm, opts.quiet);
    liquepipe::io::stop_after(opts.stop_after);
    try
    {
      if (*consolidate)
        code = liquepipe::app::consolidate(comm, opts);
      else if (*drag)
        code = liquepipe::app::drag(comm, opts);
      else if (*run)
        code = liquepipe::app::run(comm, opts);
      else if (*study)
        code = liquepipe::app::study(comm, opts, group_size);
      else if (*calibrate)
        code = liquepipe::app::calibrate(comm, opts, group_size);
    }
    catch (const std::exception& e)
    {
      // Every rank reads the same scene and fails the same way: report once.
      if (rank == 0)
        std::fprintf(stderr, "liquepipe: error: %s\n", e.what());
      code = 1;
    }
  }
  if (const PetscErrorCode ierr = PetscFinalize())
  {
    std::fprintf(stderr, "liquepipe: error: PetscFinalize returned %d\n", int(ierr));
    return code == 0 ? 1 : code;
  }
  return code;
}
