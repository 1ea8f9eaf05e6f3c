#include "commands.h"

#include "../flow/BinghamStokes.h"
#include "../flow/MeshAdaptation.h"
#include "../io/FlowScene.h"
#include "../io/Results.h"
#include "../io/XdmfTimeSeries.h"
#include "../io/Scene.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/io/XDMFFile.h>
#include <dolfinx/mesh/Mesh.h>
#include <dolfinx/mesh/Topology.h>

namespace liquepipe::app
{
namespace
{
/// The error estimate of one force (drag --verify).
struct VerifyEstimate
{
  double F_coarser = 0, F_finer = 0, F_sharper = 0, sharper = 0;
  std::int64_t unknowns_coarser = 0, unknowns_finer = 0;
  double rate = 0;            ///< error ~ unknowns^-rate
  bool rate_observed = false; ///< false: the three forces were not monotone
  double mesh_error = 0, regularization_error = 0, error = 0; ///< [N/m], F - F_converged
};

/// Convergence rates in unknowns assumed when the three meshes do not show
/// one: measured on the plastic-limit drag (demos/drag/README.md), uniform
/// meshes 0.58 ... 0.69, adaptive sequences about 1.7.
constexpr double assumed_rate_uniform = 0.65;
constexpr double assumed_rate_adaptive = 1.7;
/// drag --verify sharpens the regularisation by this factor; its error is
/// taken to fall like 1/m (Papanastasiou) or epsilon.
constexpr double sharpening = 3;

/// @brief Estimate the error of the force of `flow` (drag --verify):
/// Richardson extrapolation in the unknowns through three meshes, with the
/// rate they show (or the assumed one where they are not monotone), plus
/// the change under a 3x sharper regularisation divided by 2/3 (the
/// regularisation error falls like 1/m). Uniform meshes: the scene's
/// sizes x sqrt 2 and / sqrt 2 (half and twice the unknowns). Adaptive
/// sequences: the level before the final one, and one more adaptive cycle
/// at twice the final unknowns.
template <typename DragOf, typename Log>
VerifyEstimate verify_force(BinghamStokes& flow, const meshing::Domain& domain,
                            const MeshBuilder& build, const SequencedSolve& seq,
                            const MeshSequenceParameters& sequence,
                            const FlowParameters& params, const CaseSetup& setup,
                            double regularization, DragOf drag_of, Log log)
{
  VerifyEstimate e;
  const bool adaptive = sequence.adapt_cycles > 0;
  const double F0 = drag_of(flow.pipe_force().reaction);
  const double N0 = double(flow.num_dofs());
  double F[2], N[2];
  for (int i = 0; i < 2; ++i)
  {
    if (adaptive and i == 0)
    {
      const MeshLevel& before = seq.levels.at(seq.levels.size() - 2);
      F[0] = drag_of(before.reaction);
      N[0] = double(before.unknowns);
      continue;
    }
    meshing::Domain d;
    if (adaptive)
    {
      std::vector<double> eta = flow.cell_error_indicator();
      std::int64_t cells = std::int64_t(eta.size());
      MPI_Allreduce(MPI_IN_PLACE, &cells, 1, MPI_INT64_T, MPI_SUM, domain.mesh->comm());
      SizeMap map = size_map(*domain.mesh, eta, 2 * cells, domain.pipe_centre,
                             domain.pipe_radius, sequence.sizes);
      d = build(1.0, &map);
    }
    else
      d = build(i == 0 ? std::sqrt(2.0) : 1 / std::sqrt(2.0), nullptr);
    std::unique_ptr<BinghamStokes> solver;
    MeshLevel level = solve_on(d, flow, params, setup, solver);
    F[i] = drag_of(level.reaction);
    N[i] = double(level.unknowns);
    if (!level.stats.converged)
      throw std::runtime_error("drag --verify: the solve on the "
                               + std::string(i == 0 ? "coarser" : "finer")
                               + " mesh did not converge: " + level.stats.message);
    log(fmt::format("verify: {} mesh, {} unknowns: F_drag = {:.6g} N/m ({} Newton "
                    "iterations, {:.2f} s)",
                    i == 0 ? "coarser" : "finer", level.unknowns, F[i],
                    level.stats.newton_iterations, level.stats.seconds));
  }
  e.F_coarser = F[0];
  e.F_finer = F[1];
  e.unknowns_coarser = std::int64_t(N[0]);
  e.unknowns_finer = std::int64_t(N[1]);

  // F(N) = F_inf + C N^-q through the three points: q from the ratio of
  // the differences (monotone in q), then C from the finer pair.
  const double d1 = F[0] - F0, d2 = F0 - F[1];
  auto ratio = [&](double q)
  { return (std::pow(N[0], -q) - std::pow(N0, -q)) / (std::pow(N0, -q) - std::pow(N[1], -q)); };
  double q = adaptive ? assumed_rate_adaptive : assumed_rate_uniform;
  if (d1 * d2 > 0 and N[0] < N0 and N0 < N[1])
  {
    const double target = d1 / d2;
    double lo = 0.1, hi = 4.0;
    if (target > ratio(lo) and target < ratio(hi))
    {
      for (int it = 0; it < 80; ++it)
      {
        const double mid = 0.5 * (lo + hi);
        (ratio(mid) < target ? lo : hi) = mid;
      }
      q = 0.5 * (lo + hi);
      e.rate_observed = true;
    }
  }
  e.rate = q;
  e.mesh_error = d2 * std::pow(N0, -q) / (std::pow(N0, -q) - std::pow(N[1], -q));

  // Sharper regularisation on this mesh, warm, then back.
  // 3x: a warm Newton solve takes it in one step (10x needs continuation:
  // measured 138 iterations on the plastic limit, against 12 for 3x).
  e.sharper = params.regularization == Regularization::papanastasiou
                  ? sharpening * regularization
                  : regularization / sharpening;
  flow.checkpoint();
  flow.set_regularization_parameter(e.sharper);
  FlowSolveStats st = flow.solve();
  if (!st.converged)
    throw std::runtime_error("drag --verify: the solve with the sharper "
                             "regularisation did not converge: " + st.message);
  e.F_sharper = drag_of(flow.pipe_force().reaction);
  log(fmt::format("verify: regularisation {:.4g}: F_drag = {:.6g} N/m ({} Newton "
                  "iterations, {:.2f} s)",
                  e.sharper, e.F_sharper, st.newton_iterations, st.seconds));
  flow.restore_checkpoint();
  flow.set_regularization_parameter(regularization);
  e.regularization_error = (F0 - e.F_sharper) / (1 - 1 / sharpening);
  e.error = e.mesh_error + e.regularization_error;
  return e;
}
} // namespace

int drag(MPI_Comm comm, const CommonOptions& options)
{
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  auto log = io::logger();

  // Read and validate everything before meshing or touching the results.
  io::Scene scene = io::Scene::from_file(options.scene_file);
  const std::string name = io::read_scene_name(scene);
  const io::DomainSpec domain_spec = io::read_domain(scene);
  FlowParameters params = io::read_flow_parameters(scene);
  const io::FluidSpec fluid = io::read_fluid(scene);
  const double D = domain_spec.pipe_diameter();

  auto direction = scene.numbers("drag.direction", std::vector<double>{1.0, 0.0},
                                 io::Range{-1, 1, true, true, ""});
  if (direction.size() != 2 or std::hypot(direction[0], direction[1]) < 1e-12)
    scene.fail("drag.direction", "must be a non-zero 2-vector [x, y]");
  const double dn = std::hypot(direction[0], direction[1]);
  direction = {direction[0] / dn, direction[1] / dn};
  if (domain_spec.kind == "half_tank" and std::abs(direction[0]) > 0)
    scene.fail("drag.direction",
               "must be vertical [0, +-1] on a half_tank (symmetry line)");
  const std::vector<double> speeds = scene.numbers(
      "drag.speeds", std::nullopt,
      io::Range::between(0.0, 100.0, "m/s (pipes in soil: mm/s to m/s)"));
  if (speeds.empty())
    scene.fail("drag.speeds", "needs at least one speed");
  const std::vector<double> bingham = scene.numbers(
      "drag.bingham_numbers", std::vector<double>{}, io::Range::between(0.0, 1e9));
  const std::vector<double> sweep = scene.numbers(
      "drag.regularization_values", std::vector<double>{},
      io::Range{0.0, 1e10, false, true, ""});
  if (!bingham.empty() and !sweep.empty())
    scene.fail("drag.regularization_values",
               "cannot be combined with drag.bingham_numbers (one sweep at a time)");
  if ((!bingham.empty() or !sweep.empty()) and speeds.size() != 1)
    scene.fail("drag.speeds", "must hold exactly one speed when sweeping Bingham "
                              "numbers or regularization values");
  const MeshSequenceParameters sequence = io::read_mesh_sequence(scene, domain_spec);
  const bool xdmf = scene.flag("output.xdmf", true);
  const bool plots = scene.flag("output.plots", true);
  scene.check_no_unknown_keys();

  // The cases: (U, tau_y, m-or-epsilon).
  struct Case
  {
    double U, tau_y, reg;
  };
  std::vector<Case> cases;
  if (!bingham.empty())
    for (double Bi : bingham)
      cases.push_back({speeds[0], Bi * fluid.viscosity * speeds[0] / D,
                       params.regularization_parameter});
  else if (!sweep.empty())
    for (double r : sweep)
      cases.push_back({speeds[0], fluid.yield_stress, r});
  else
    for (double U : speeds)
      cases.push_back({U, fluid.yield_stress, params.regularization_parameter});

  const std::filesystem::path dir
      = options.out_dir ? *options.out_dir : std::filesystem::path("results") / name;
  log->info("liquepipe drag: scene '{}' from {}", name, options.scene_file.string());
  log->info("{}", params.describe());
  log->info("{}{}", sequence.describe(),
            options.verify ? fmt::format("; --verify: coarser and finer mesh, 10x "
                                         "sharper regularisation, tolerance {:g}",
                                         options.verify_tolerance)
                           : std::string());

  const auto t_mesh = clock::now();
  meshing::Domain domain = io::build_domain(comm, domain_spec);
  const double mesh_seconds
      = std::chrono::duration<double>(clock::now() - t_mesh).count();
  // Without a mesh sequence one solver serves all cases (warm starts);
  // with one, each case runs its own sequence from the scene's mesh.
  const bool sequenced = sequence.active() or options.verify;
  // The augmented Lagrangian has no error indicator of its own: with an
  // [adaptivity] table the mesh sequence is found by the regularised solver
  // (same mechanism, slip lines at the same places) and the exact-yield
  // solve runs on its final mesh.
  const bool exact_yield = params.method == FlowMethod::augmented_lagrangian;
  if (exact_yield and options.verify)
    scene.fail("solver.method",
               "\"augmented_lagrangian\" has no --verify yet (no error "
               "indicator of its own); run without --verify, or choose "
               "\"regularized_newton\"");
  FlowParameters sequence_params = params;
  sequence_params.method = FlowMethod::regularized_newton;
  std::unique_ptr<FlowSolver> shared_flow;
  if (!sequenced)
    shared_flow = make_flow_solver(domain, params);
  // A sequence builds its solvers per mesh (their unknowns are logged per
  // level): the scene's mesh is described by its cells, not by a solver
  // set up only to count them.
  const std::string size
      = shared_flow
            ? fmt::format("{} unknowns (P2/P1)", shared_flow->num_dofs())
            : fmt::format("{} cells",
                          domain.mesh->topology().index_map(2)->size_global());
  log->info("{} mesh: D = {} m, {}, meshed in {:.2f} s; {} case(s); output to {}",
            domain_spec.kind, D, size, mesh_seconds, cases.size(), dir.string());
  const MeshBuilder build = [&](double factor, const SizeMap* map)
  { return io::build_domain(comm, domain_spec, factor, map); };

  io::ResultsDirectory results(comm, dir);
  // SIGINT/SIGTERM: the case in progress finishes, the cases done are
  // committed, then exit 128 + signal.
  io::catch_interrupts();
  int interrupted = 0;
  io::write_text(comm, results.staged("scene.toml"), scene.resolved_text());
  io::CsvWriter table(
      comm, results.staged("drag.csv"),
      {"U", "Fx", "Fy", "F_drag", "Bi", "newton_iterations", "wall_time",
       "Fx_traction", "Fy_traction", "F_drag_traction", "tau_y", "eta",
       "regularization", "stages", "converged", "dissipation", "unknowns",
       "final_newton_iterations", "meshes"});
  std::unique_ptr<io::CsvWriter> levels_table, verify_table;
  if (sequence.active())
    levels_table = std::make_unique<io::CsvWriter>(
        comm, results.staged("levels.csv"),
        std::vector<std::string>{"case", "level", "kind", "unknowns", "cells",
                                 "F_drag", "newton_iterations", "converged",
                                 "solve_time", "mesh_time", "transfer_time",
                                 "indicator_sum"});
  if (options.verify)
    verify_table = std::make_unique<io::CsvWriter>(
        comm, results.staged("verify.csv"),
        std::vector<std::string>{
            "case", "U", "Bi", "F_drag", "unknowns", "F_drag_coarser",
            "unknowns_coarser", "F_drag_finer", "unknowns_finer", "observed_rate",
            "F_drag_sharper", "regularization_sharper", "mesh_error",
            "regularization_error", "error_estimate", "relative_error_estimate",
            "F_drag_extrapolated", "tolerance", "within_tolerance", "wall_time"});
  std::unique_ptr<dolfinx::io::XDMFFile> file;
  // One file for all cases on the scene's mesh. Adapted meshes differ per
  // case, and dolfinx's XDMF functions refer to the file's mesh: one file
  // per case then, fields.xdmf for the last (the one plot_drag.py draws),
  // fields_case<k>.xdmf for the others.
  const bool adapted = sequence.adapt_cycles > 0;
  if (xdmf and !adapted)
  {
    file = std::make_unique<dolfinx::io::XDMFFile>(
        comm, results.staged("fields.xdmf"), "w");
    file->write_mesh(*domain.mesh);
  }

  // Archimedes: the hydrostatic force on the (full) pipe, -rho A g.
  const double area = std::numbers::pi * D * D / 4;
  const std::array<double, 2> F_h = {-params.density * area * params.gravity[0],
                                     -params.density * area * params.gravity[1]};
  auto drag_of = [&](const std::array<double, 2>& F)
  { return -((F[0] - F_h[0]) * direction[0] + (F[1] - F_h[1]) * direction[1]); };
  int failures = 0, warnings = 0;
  std::size_t cases_done = 0;
  for (std::size_t k = 0; k < cases.size(); ++k)
  {
    if ((interrupted = io::stop_requested(comm)))
    {
      log->warn("interrupted by {} after {} of {} case(s): drag.csv holds the cases done",
                io::signal_name(interrupted), k, cases.size());
      break;
    }
    cases_done = k + 1;
    const Case& c = cases[k];
    const CaseSetup setup = [&](FlowSolver& f)
    {
      f.set_uniform_rheology(fluid.viscosity, c.tau_y);
      f.set_pipe_velocity({c.U * direction[0], c.U * direction[1]});
      f.set_regularization_parameter(c.reg);
    };
    FlowSolver* flow = shared_flow.get();
    std::unique_ptr<FlowSolver> exact_flow;
    FlowSolveStats st;
    SequencedSolve seq;
    int final_iterations = 0;
    if (!sequenced)
    {
      setup(*flow);
      st = flow->solve();
      final_iterations = st.newton_iterations;
    }
    else
    {
      auto progress = [&](const MeshLevel& L)
      {
        log->info("  case {}, {} mesh: {} unknowns, F_drag = {:.6g} N/m, {} "
                  "Newton iterations{}, {:.2f} s solve, {:.2f} s mesh, {:.2f} s "
                  "transfer",
                  k + 1, L.kind, L.unknowns, drag_of(L.reaction), L.stats.newton_iterations,
                  L.stats.converged ? "" : " (not converged)", L.stats.seconds,
                  L.mesh_seconds, L.transfer_seconds);
      };
      seq = solve_sequence(build, domain, sequence_params, sequence, setup, progress);
      flow = seq.flow.get();
      st = seq.levels.back().stats;
      final_iterations = st.newton_iterations;
      st.newton_iterations = seq.total_iterations();
      for (std::size_t l = 0; l + 1 < seq.levels.size(); ++l)
        st.seconds += seq.levels[l].stats.seconds;
      if (exact_yield)
      {
        // The sequence's time counts; its iterations are Newton's, the
        // final ones ALG2's.
        exact_flow = make_flow_solver(seq.domain, params);
        setup(*exact_flow);
        const double sequence_seconds = st.seconds;
        st = exact_flow->solve();
        log->info("  case {}, exact yield on the final mesh: {} unknowns, F_drag = "
                  "{:.6g} N/m, {} ALG2 iterations{}, {:.2f} s (mesh sequence {:.2f} s)",
                  k + 1, exact_flow->num_dofs(), drag_of(exact_flow->pipe_force().reaction),
                  st.newton_iterations, st.converged ? "" : " (not converged)",
                  st.seconds, sequence_seconds);
        final_iterations = st.newton_iterations;
        st.seconds += sequence_seconds;
        flow = exact_flow.get();
      }
    }
    if (!st.converged)
    {
      ++failures;
      log->warn("case {}: not converged ({}); row written with converged = 0",
                k + 1, st.message);
    }
    PipeForce f = flow->pipe_force();
    const double Bi = c.U > 0 ? c.tau_y * D / (fluid.viscosity * c.U)
                              : std::numeric_limits<double>::infinity();
    const double F_drag = drag_of(f.reaction);
    table.row({c.U, f.reaction[0], f.reaction[1], F_drag, Bi,
               double(st.newton_iterations), st.seconds, f.traction[0],
               f.traction[1], drag_of(f.traction), c.tau_y, fluid.viscosity,
               st.final_parameter, double(st.stages), double(st.converged),
               flow->dissipation(), double(flow->num_dofs()),
               double(final_iterations), double(std::max<std::size_t>(1, seq.levels.size()))});
    if (levels_table)
    {
      // The force of each level was not kept: the final one is exact, the
      // others are reported from their solves' meshes as nan.
      for (std::size_t l = 0; l < seq.levels.size(); ++l)
      {
        const MeshLevel& L = seq.levels[l];
        const bool last = l + 1 == seq.levels.size();
        levels_table->row({double(k + 1), double(l + 1), L.kind == "coarse" ? 0.0 : L.kind == "adapted" ? 1.0 : 2.0,
                           double(L.unknowns), double(L.cells),
                           drag_of(L.reaction), double(L.stats.newton_iterations),
                           double(L.stats.converged), L.stats.seconds, L.mesh_seconds,
                           L.transfer_seconds, L.indicator_sum});
      }
    }
    log->info("case {}/{}: U = {:.4g} m/s, Bi = {:.4g}: F = ({:.6g}, {:.6g}) N/m, "
              "F_drag = {:.6g} N/m = {:.4f} tau_y D; {} unknowns, {} {} "
              "iterations ({} on the final mesh) in {} stage(s), {:.2f} s",
              k + 1, cases.size(), c.U, Bi, f.reaction[0], f.reaction[1], F_drag,
              c.tau_y > 0 ? F_drag / (c.tau_y * D) : 0.0, flow->num_dofs(),
              st.newton_iterations,
              exact_yield ? "ALG2" : "Newton", final_iterations, st.stages, st.seconds);
    if (file)
      for (auto& field : flow->output_fields())
        file->write_function(*field, double(k));
    if (xdmf and adapted)
    {
      const std::string name = k + 1 == cases.size()
                                   ? std::string("fields.xdmf")
                                   : fmt::format("fields_case{}.xdmf", k + 1);
      dolfinx::io::XDMFFile case_file(comm, results.staged(name), "w");
      case_file.write_mesh(*flow->mesh());
      for (auto& field : flow->output_fields())
        case_file.write_function(*field, double(k));
      case_file.close();
      io::merge_xdmf_time_series(comm, results.staged(name));
    }

    if (options.verify)
    {
      const auto t_verify = clock::now();
      VerifyEstimate e = verify_force(
          *seq.flow, seq.domain.mesh ? seq.domain : domain, build, seq, sequence, params,
          setup, c.reg, drag_of, [&](const std::string& m) { log->info("  case {} {}", k + 1, m); });
      const double rel = std::abs(e.error) / std::abs(F_drag);
      const bool ok = rel <= options.verify_tolerance;
      verify_table->row({double(k + 1), c.U, Bi, F_drag, double(flow->num_dofs()),
                         e.F_coarser, double(e.unknowns_coarser), e.F_finer,
                         double(e.unknowns_finer), e.rate, e.F_sharper, e.sharper,
                         e.mesh_error, e.regularization_error, e.error, rel,
                         F_drag - e.error, options.verify_tolerance, double(ok),
                         std::chrono::duration<double>(clock::now() - t_verify).count()});
      log->info("verify case {}: F_drag = {:.6g} N/m; coarser mesh ({} unknowns) "
                "{:.6g}, finer ({} unknowns) {:.6g}, observed rate {:.2f}{}; "
                "regularisation {:.4g} -> {:.6g}",
                k + 1, F_drag, e.unknowns_coarser, e.F_coarser, e.unknowns_finer,
                e.F_finer, e.rate, e.rate_observed ? "" : " (assumed: not monotone)",
                e.sharper, e.F_sharper);
      log->info("verify case {}: estimated error {:+.3g} N/m ({:.2g} %: mesh {:+.3g}, "
                "regularisation {:+.3g}); extrapolated F_drag = {:.6g} N/m",
                k + 1, e.error, 100 * rel, e.mesh_error, e.regularization_error,
                F_drag - e.error);
      if (!ok)
      {
        ++warnings;
        log->warn("verify case {}: the estimated error {:.2g} % exceeds the "
                  "tolerance {:.2g} %: refine the mesh (domain.pipe_segments, "
                  "domain.far_size, or adaptivity.cycles / target_unknowns) or "
                  "sharpen the regularisation",
                  k + 1, 100 * rel, 100 * options.verify_tolerance);
      }
    }
    io::work_unit_done(); // --stop-after-cases
  }
  if (file)
  {
    file->close();
    io::merge_xdmf_time_series(comm, results.staged("fields.xdmf"));
  }
  results.commit();
  if (plots and options.plots)
    io::run_plot_script(comm, "plot_drag.py", dir, options.quiet);
  if (interrupted)
  {
    log->warn("stopped by {}: {} of {} case(s) done, results in {}",
              io::signal_name(interrupted), cases_done, cases.size(), dir.string());
    return 128 + interrupted;
  }
  log->info("done: {} case(s), {} failed{}; total {:.2f} s; results in {}",
            cases.size(), failures,
            options.verify ? fmt::format(", {} above the verify tolerance", warnings)
                           : std::string(),
            std::chrono::duration<double>(clock::now() - t_start).count(),
            dir.string());
  return failures == 0 ? 0 : 2;
}

} // namespace liquepipe::app
