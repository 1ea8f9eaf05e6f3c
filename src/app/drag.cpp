#include "commands.h"

#include "../flow/BinghamStokes.h"
#include "../io/FlowScene.h"
#include "../io/Results.h"
#include "../io/Scene.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include <dolfinx/fem/Function.h>
#include <dolfinx/io/XDMFFile.h>
#include <dolfinx/mesh/Mesh.h>

namespace liquepipe::app
{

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
      "drag.speeds", std::nullopt, io::Range::at_least(0.0, "m/s"));
  if (speeds.empty())
    scene.fail("drag.speeds", "needs at least one speed");
  const std::vector<double> bingham = scene.numbers(
      "drag.bingham_numbers", std::vector<double>{}, io::Range::at_least(0.0));
  const std::vector<double> sweep = scene.numbers(
      "drag.regularization_values", std::vector<double>{}, io::Range::positive());
  if (!bingham.empty() and !sweep.empty())
    scene.fail("drag.regularization_values",
               "cannot be combined with drag.bingham_numbers (one sweep at a time)");
  if ((!bingham.empty() or !sweep.empty()) and speeds.size() != 1)
    scene.fail("drag.speeds", "must hold exactly one speed when sweeping Bingham "
                              "numbers or regularization values");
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

  const auto t_mesh = clock::now();
  meshing::Domain domain = io::build_domain(comm, domain_spec);
  BinghamStokes flow(domain, params);
  log->info("{} mesh: D = {} m, {} unknowns (P2/P1), meshed in {:.2f} s; {} "
            "case(s); output to {}",
            domain_spec.kind, D, flow.num_dofs(),
            std::chrono::duration<double>(clock::now() - t_mesh).count(),
            cases.size(), dir.string());

  io::ResultsDirectory results(comm, dir);
  io::write_text(comm, results.staged("scene.toml"), scene.resolved_text());
  io::CsvWriter table(
      comm, results.staged("drag.csv"),
      {"U", "Fx", "Fy", "F_drag", "Bi", "newton_iterations", "wall_time",
       "Fx_traction", "Fy_traction", "F_drag_traction", "tau_y", "eta",
       "regularization", "stages", "converged", "dissipation"});
  std::unique_ptr<dolfinx::io::XDMFFile> file;
  if (xdmf)
  {
    file = std::make_unique<dolfinx::io::XDMFFile>(
        comm, results.staged("fields.xdmf"), "w");
    file->write_mesh(*flow.mesh());
  }

  // Archimedes: the hydrostatic force on the (full) pipe, -rho A g.
  const double area = std::numbers::pi * D * D / 4;
  const std::array<double, 2> F_h = {-params.density * area * params.gravity[0],
                                     -params.density * area * params.gravity[1]};
  int failures = 0;
  for (std::size_t k = 0; k < cases.size(); ++k)
  {
    const Case& c = cases[k];
    flow.set_uniform_rheology(fluid.viscosity, c.tau_y);
    flow.set_pipe_velocity({c.U * direction[0], c.U * direction[1]});
    flow.set_regularization_parameter(c.reg);
    FlowSolveStats st = flow.solve();
    if (!st.converged)
    {
      ++failures;
      log->warn("case {}: not converged ({}); row written with converged = 0",
                k + 1, st.message);
    }
    PipeForce f = flow.pipe_force();
    auto drag_of = [&](const std::array<double, 2>& F)
    {
      return -((F[0] - F_h[0]) * direction[0] + (F[1] - F_h[1]) * direction[1]);
    };
    const double Bi = c.U > 0 ? c.tau_y * D / (fluid.viscosity * c.U)
                              : std::numeric_limits<double>::infinity();
    const double F_drag = drag_of(f.reaction);
    table.row({c.U, f.reaction[0], f.reaction[1], F_drag, Bi,
               double(st.newton_iterations), st.seconds, f.traction[0],
               f.traction[1], drag_of(f.traction), c.tau_y, fluid.viscosity,
               st.final_parameter, double(st.stages), double(st.converged),
               flow.dissipation()});
    log->info("case {}/{}: U = {:.4g} m/s, Bi = {:.4g}: F = ({:.6g}, {:.6g}) N/m, "
              "F_drag = {:.6g} N/m = {:.4f} tau_y D; {} Newton iterations in {} "
              "stage(s), {:.2f} s",
              k + 1, cases.size(), c.U, Bi, f.reaction[0], f.reaction[1], F_drag,
              c.tau_y > 0 ? F_drag / (c.tau_y * D) : 0.0, st.newton_iterations,
              st.stages, st.seconds);
    if (file)
      for (auto& field : flow.output_fields())
        file->write_function(*field, double(k));
  }
  if (file)
    file->close();
  results.commit();
  if (plots and options.plots)
    io::run_plot_script(comm, "plot_drag.py", dir, options.quiet);
  log->info("done: {} case(s), {} failed; total {:.2f} s; results in {}",
            cases.size(), failures,
            std::chrono::duration<double>(clock::now() - t_start).count(),
            dir.string());
  return failures == 0 ? 0 : 2;
}

} // namespace liquepipe::app
