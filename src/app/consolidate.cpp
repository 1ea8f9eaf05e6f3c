#include "commands.h"

#include "../consolidation/Reconsolidation1D.h"
#include "../io/ConsolidationScene.h"
#include "../io/Results.h"
#include "../io/XdmfTimeSeries.h"
#include "../io/Scene.h"

#include <chrono>
#include <fmt/format.h>
#include <cmath>
#include <sstream>

#include <dolfinx/fem/Function.h>
#include <dolfinx/io/XDMFFile.h>
#include <dolfinx/mesh/Mesh.h>

namespace liquepipe::app
{
namespace
{
std::string depth_column(double z)
{
  std::ostringstream s;
  s << "u_e@z=" << z;
  return s.str();
}
} // namespace

int consolidate(MPI_Comm comm, const CommonOptions& options)
{
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  auto log = io::logger();

  // Read and validate everything before touching the results directory.
  io::Scene scene = io::Scene::from_file(options.scene_file);
  const std::string name = io::read_scene_name(scene);
  ConsolidationParameters params = io::read_consolidation_parameters(scene);
  io::ConsolidationOutput out = io::read_consolidation_output(scene, params);
  scene.check_no_unknown_keys();

  const std::filesystem::path dir
      = options.out_dir ? *options.out_dir : std::filesystem::path("results") / name;
  log->info("liquepipe consolidate: scene '{}' from {}", name,
            options.scene_file.string());
  log->info("{}", params.describe());

  Reconsolidation1D solver(comm, params);
  log->info("1D mesh: {} nodes on 0 <= z <= {} m; output to {}",
            solver.num_dofs(), params.layer_thickness, dir.string());

  io::ResultsDirectory results(comm, dir);
  io::write_text(comm, results.staged("scene.toml"), scene.resolved_text());

  io::CsvWriter isochrones(comm, results.staged("isochrones.csv"),
                           {"t", "z", "u_e", "sigma_v_eff", "p_eff", "e", "k",
                            "E_oed"});
  std::vector<std::string> ts_cols = {"t"};
  for (double z : out.depths)
    ts_cols.push_back(depth_column(z));
  io::CsvWriter timeseries(comm, results.staged("timeseries.csv"), ts_cols);
  io::CsvWriter balance(comm, results.staged("dissipation.csv"),
                        {"t", "dt", "newton_iterations",
                         "degree_of_dissipation", "max_u_e", "settlement",
                         "settlement_small_strain", "expelled_water",
                         "fully_reconsolidated"});

  std::unique_ptr<dolfinx::io::XDMFFile> xdmf;
  if (out.xdmf)
  {
    xdmf = std::make_unique<dolfinx::io::XDMFFile>(
        comm, results.staged("fields.xdmf"), "w");
    xdmf->write_mesh(*solver.mesh());
  }

  auto write_time_series = [&](double t)
  {
    std::vector<double> row = {t};
    for (double z : out.depths)
      row.push_back(solver.excess_pore_pressure(z));
    timeseries.row(row);
  };
  auto write_output = [&](double t)
  {
    ConsolidationProfile p = solver.profile();
    for (std::size_t i = 0; i < p.z.size(); ++i)
      isochrones.row({t, p.z[i], p.u_e[i], p.sigma_v_eff[i], p.p_eff[i],
                      p.void_ratio[i], p.permeability[i],
                      p.oedometer_stiffness[i]});
    if (xdmf)
      for (auto& f : solver.output_fields())
        xdmf->write_function(*f, t);
  };

  write_output(0.0);
  write_time_series(0.0);
  balance.row({0.0, 0.0, 0.0, 0.0, solver.max_excess_pore_pressure(), 0.0, 0.0,
               0.0, 0.0});

  double solve_seconds = 0;
  int total_steps = 0, total_newton = 0, total_rejected = 0;
  // Stop when the layer has fully re-consolidated (the state is final) or at
  // end_time, whichever comes first; SIGINT/SIGTERM stop after the step.
  io::catch_interrupts();
  int interrupted = 0;
  bool reconsolidated = false;
  const auto t_loop = clock::now();
  auto last_progress = clock::now();
  double t_prev = 0;
  const bool every_output = out.end_time / out.interval <= 200;
  std::string failure;
  try
  {
  while (solver.time() < out.end_time and !reconsolidated and !interrupted)
  {
    // Step to the next output time, one accepted step at a time, so that the
    // time series has every step.
    const double t_out = out.next_time(t_prev);
    int steps = 0, newton = 0;
    double last_dt = 0;
    while (solver.time() < t_out)
    {
      if (total_steps + steps >= io::ConsolidationOutput::max_steps)
        throw ConsolidationError(fmt::format(
            "t = {:.6g} s: {} steps without the layer re-consolidating; stopping (the "
            "limit of a run). Lower time.end_time (= {:g} s) or raise "
            "consolidation_time.max_step",
            solver.time(), total_steps + steps, out.end_time));
      auto t0 = clock::now();
      // advance_to() picks its own steps; ask for one step's worth at a time.
      AdvanceStats s = solver.advance_one_step(t_out);
      solve_seconds += std::chrono::duration<double>(clock::now() - t0).count();
      steps += s.steps;
      newton += s.newton_iterations;
      total_rejected += s.rejected;
      last_dt = s.last_step;
      reconsolidated = solver.fully_reconsolidated();
      write_time_series(solver.time());
      balance.row({solver.time(), s.last_step, double(s.newton_iterations),
                   solver.degree_of_dissipation(),
                   solver.max_excess_pore_pressure(), solver.settlement(),
                   solver.settlement_small_strain(), solver.expelled_water(),
                   double(reconsolidated)});
      io::work_unit_done();
      if ((interrupted = io::stop_requested(comm)) or reconsolidated)
        break;
    }
    total_steps += steps;
    total_newton += newton;
    t_prev = solver.time();
    write_output(solver.time());
    if (std::chrono::duration<double>(clock::now() - last_progress).count() >= 2.0
        or every_output or solver.time() >= out.end_time or reconsolidated
        or interrupted)
    {
      last_progress = clock::now();
      // Done: by time, or by the dissipation when that is further (the run
      // stops at full re-consolidation, usually long before a far end time).
      const double done = std::max(solver.time() / out.end_time,
                                   solver.degree_of_dissipation());
      const double elapsed = std::chrono::duration<double>(clock::now() - t_loop).count();
      log->info("t = {:9.3f} s  dt = {:8.3g} s  steps {:4d}  Newton {:4d}  "
                "max u_e = {:9.2f} Pa  U = {:6.2f} %  ETA {}",
                solver.time(), last_dt, steps, newton, solver.max_excess_pore_pressure(),
                100 * solver.degree_of_dissipation(),
                done >= 1 or reconsolidated
                    ? std::string("0 s")
                    : fmt::format("{:.0f} s", elapsed / std::max(done, 1e-9) * (1 - done)));
    }
  }
  }
  catch (const ConsolidationError& e)
  {
    // The steps done are kept (committed below, status "failed").
    failure = e.what();
    for (auto& c : failure)
      if (c == '"')
        c = '\'';
  }
  if (reconsolidated and solver.time() < out.end_time)
    log->info("fully re-consolidated at t = {:.6g} s (U = {:.6f} %, max |u_e| <= {:g} of "
              "the initial maximum): the state is final, stopping before time.end_time "
              "= {:g} s (dissipation.csv: fully_reconsolidated = 1)",
              solver.time(), 100 * solver.degree_of_dissipation(),
              Reconsolidation1D::reconsolidated_tolerance, out.end_time);
  if (xdmf)
  {
    xdmf->close();
    io::merge_xdmf_time_series(comm, results.staged("fields.xdmf"));
  }

  const double balance_error
      = std::abs(solver.settlement() - solver.expelled_water())
        / std::max(std::abs(solver.expelled_water()), 1e-300);
  log->info("done: {} steps ({} rejected), {} Newton iterations; solve {:.3f} s, "
            "total {:.3f} s",
            total_steps, total_rejected, total_newton, solve_seconds,
            std::chrono::duration<double>(clock::now() - t_start).count());
  log->info("final: U = {:.3f} %, settlement {:.6g} m, expelled water {:.6g} m "
            "(balance error {:.2e})",
            100 * solver.degree_of_dissipation(), solver.settlement(),
            solver.expelled_water(), balance_error);

  io::write_text(comm, results.staged("summary.toml"),
                 fmt::format("# liquepipe consolidate summary (SI units)\n"
                             "status = \"{}\"{}\nend_time = {:.9g}\n"
                             "requested_end_time = {:.9g}\nfully_reconsolidated = {}\n"
                             "degree_of_dissipation = {:.9g}\nsettlement = {:.9g}\n"
                             "steps = {}\n",
                             !failure.empty() ? "failed"
                             : interrupted    ? "interrupted"
                                              : "completed",
                             failure.empty() ? std::string()
                                             : "\nfailure = \"" + failure + "\"",
                             solver.time(),
                             out.end_time, reconsolidated ? "true" : "false",
                             solver.degree_of_dissipation(), solver.settlement(),
                             total_steps));
  results.commit();
  if (!failure.empty())
  {
    log->error("consolidation stopped at t = {:.6g} s: {}", solver.time(), failure);
    log->error("the {} step(s) done are in {} (summary.toml: status = \"failed\")",
               total_steps, dir.string());
    return 2;
  }
  if (interrupted)
  {
    log->warn("interrupted by {} at t = {:.6g} s: the {} step(s) done are in {} "
              "(summary.toml: status = \"interrupted\")",
              io::signal_name(interrupted), solver.time(), total_steps, dir.string());
    return 128 + interrupted;
  }
  if (out.plots and options.plots)
  {
    if (io::run_plot_script(comm, "plot_consolidation.py", dir, options.quiet))
      log->info("plots written to {}", dir.string());
  }
  log->info("results in {}", dir.string());
  return 0;
}

} // namespace liquepipe::app
