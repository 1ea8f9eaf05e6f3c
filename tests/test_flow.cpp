// liquepipe — verification of the regularised Bingham Stokes solver.
#include <consolidation/Reconsolidation1D.h>
#include <flow/BinghamStokes.h>
#include <flow/MeshAdaptation.h>
#include <scene/ConsolidationScene.h>
#include <rheology/EnhancedBingham.h>
#include <scene/FlowScene.h>
#include <scene/Scene.h>

#include "catch_dolfinx.h"
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

using namespace liquepipe;

namespace
{
const std::string demos = LIQUEPIPE_SOURCE_DIR "/demos/drag/";

struct Setup
{
  io::DomainSpec domain;
  FlowParameters flow;
  io::FluidSpec fluid;
  double speed;
  std::vector<double> bingham;
  MeshSequenceParameters sequence; ///< [adaptivity]
};

Setup read(const std::string& file)
{
  io::Scene s = io::Scene::from_file(demos + file);
  Setup r;
  r.domain = io::read_domain(s);
  r.flow = io::read_flow_parameters(s);
  r.fluid = io::read_fluid(s);
  r.speed = s.numbers("drag.speeds", std::nullopt, io::Range{})[0];
  r.bingham = s.numbers("drag.bingham_numbers", std::vector<double>{}, io::Range{});
  r.sequence = io::read_mesh_sequence(s, r.domain);
  return r;
}

/// Exact Newtonian drag per unit length of a cylinder (radius a) translating
/// at U inside a fixed concentric cylinder (radius b).
double annulus_drag(double mu, double U, double a, double b)
{
  return 4 * std::numbers::pi * mu * U
         / (std::log(b / a) - (b * b - a * a) / (b * b + a * a));
}
} // namespace

TEST_CASE("Hydrostatics: the force on a pipe at rest is Archimedes' buoyancy",
          "[flow][hydrostatics]")
{
  Setup s = read("hydrostatics.toml");
  meshing::Domain d = io::build_domain(MPI_COMM_SELF, s.domain);
  BinghamStokes flow(d, s.flow);
  flow.set_uniform_rheology(s.fluid.viscosity, s.fluid.yield_stress);
  flow.set_pipe_velocity({0, 0});
  REQUIRE(flow.solve().converged);
  const PipeForce f = flow.pipe_force();
  const double D = s.domain.pipe_diameter();
  const double exact = s.flow.density * 9.81 * std::numbers::pi * D * D / 4;
  std::printf("hydrostatics: F_y = %.9g N/m (reaction), %.9g (traction), exact "
              "%.9g: relative errors %.2e, %.2e (tol 1e-6 for the reaction); "
              "F_x = %.2e N/m\n",
              f.reaction[1], f.traction[1], exact, f.reaction[1] / exact - 1,
              f.traction[1] / exact - 1, f.reaction[0]);
  CHECK(std::abs(f.reaction[1] / exact - 1) <= 1e-6);
  CHECK(std::abs(f.reaction[0]) <= 1e-6 * exact);
}

TEST_CASE("Newtonian drag in a concentric annulus matches the exact Stokes "
          "solution",
          "[flow][annulus]")
{
  for (const char* file : {"annulus_newtonian.toml", "annulus_newtonian_01.toml"})
  {
    Setup s = read(file);
    const double a = s.domain.annulus.inner_radius, b = s.domain.annulus.outer_radius;
    const double exact = annulus_drag(s.fluid.viscosity, s.speed, a, b);
    std::vector<double> errors;
    const std::vector<int> refinements = {16, 32, s.domain.annulus.inner_segments};
    for (int n : refinements)
    {
      io::DomainSpec spec = s.domain;
      const double f = double(n) / s.domain.annulus.inner_segments;
      spec.annulus.inner_segments = n;
      spec.annulus.outer_size = s.domain.annulus.outer_size / f;
      meshing::Domain d = io::build_domain(MPI_COMM_SELF, spec);
      BinghamStokes flow(d, s.flow);
      flow.set_uniform_rheology(s.fluid.viscosity, 0.0);
      flow.set_pipe_velocity({s.speed, 0});
      REQUIRE(flow.solve().converged);
      const PipeForce F = flow.pipe_force();
      const double err = std::abs(-F.reaction[0] / exact - 1);
      const double err_t = std::abs(-F.traction[0] / exact - 1);
      std::printf("%s a/b = %.2f, %3d pipe edges, %6lld unknowns: F = %.7g "
                  "(exact %.7g), error %.2e (traction %.2e)",
                  file, a / b, n, (long long)flow.num_dofs(), -F.reaction[0],
                  exact, err, err_t);
      if (!errors.empty())
        std::printf(", observed order %.2f", std::log(errors.back() / err) / std::log(2.0));
      std::printf("\n");
      errors.push_back(err);
    }
    CHECK(errors.back() <= 0.005);
    CHECK(errors[1] < errors[0]);
  }
}

TEST_CASE("Plastic limit: rough pipe at high Bingham number approaches "
          "Randolph & Houlsby (1984)",
          "[flow][plastic]")
{
  // The shipped scene as `drag` runs it (an adaptive mesh sequence to about
  // 20 k unknowns) in CI; ctest -L full asks the sequence for 4x the
  // unknowns.
  Setup s = read("plastic_limit.toml");
  MeshSequenceParameters sequence = s.sequence;
  const bool full = std::getenv("LIQUEPIPE_FULL") != nullptr;
  if (full)
  {
    sequence.adapt_cycles += 2;
    sequence.target_unknowns *= 4;
  }
  const double D = s.domain.pipe_diameter(), U = s.speed, eta = s.fluid.viscosity;
  const double Bi = s.bingham.at(0);
  REQUIRE(Bi >= 1000);
  const double tau_y = Bi * eta * U / D;
  const CaseSetup setup = [&](FlowSolver& f)
  {
    f.set_uniform_rheology(eta, tau_y);
    f.set_pipe_velocity({U, 0});
    f.set_regularization_parameter(s.flow.newton.regularization_parameter);
  };
  const MeshBuilder build = [&](double factor, const SizeMap* map)
  { return io::build_domain(MPI_COMM_SELF, s.domain, factor, map); };
  SequencedSolve result = solve_sequence(
      build, io::build_domain(MPI_COMM_SELF, s.domain), s.flow, sequence, setup);
  REQUIRE(result.converged);
  FlowSolver& flow = *result.flow;
  const PipeForce F = flow.pipe_force();
  const double N = -F.reaction[0] / (tau_y * D);
  const double limit = 2 * std::numbers::pi + 4 * std::sqrt(2.0);
  // The drag converged in the mesh at m U/D = 100, Bi = 1e4 (test_adaptivity.cpp).
  const double converged = 12.02;
  std::printf("plastic limit (%s sequence, %zu meshes, %lld unknowns, Bi = %g, "
              "m = %g s): F/(tau_y D) = %.4f (traction %.4f), Randolph & "
              "Houlsby %.4f, difference %+.2f %% (tol 1 %%); vs the converged "
              "%.2f %+.2f %%%s; %d Newton iterations, %d on the final mesh\n",
              full ? "refined" : "shipped", result.levels.size(),
              (long long)flow.num_dofs(), Bi, s.flow.newton.regularization_parameter, N,
              -F.traction[0] / (tau_y * D), limit, 100 * (N / limit - 1), converged,
              100 * (N / converged - 1), full ? " (tol 0.3 %)" : "",
              result.total_iterations(), result.levels.back().stats.newton_iterations);
  CHECK(std::abs(N / limit - 1) <= 0.01);
  if (full)
    CHECK(std::abs(N / converged - 1) <= 0.003);
  // Work balance: the drag power equals the dissipation.
  CHECK(flow.dissipation() == Approx(-F.reaction[0] * U).epsilon(1e-6));
}

TEST_CASE("Continuation in the regularisation converges from a cold start",
          "[flow][continuation]")
{
  // The fallback path on its own (direct Newton disabled), on a reduced
  // plastic-limit mesh: it must reach the target and agree with the direct
  // solve.
  Setup s = read("plastic_limit.toml");
  s.domain.tank.pipe_segments = 48;
  s.domain.tank.far_size = 4.0;
  meshing::Domain d = io::build_domain(MPI_COMM_SELF, s.domain);
  const double D = s.domain.pipe_diameter(), U = s.speed, eta = s.fluid.viscosity;
  const double tau_y = 1000 * eta * U / D;
  double N[2];
  for (int direct = 0; direct < 2; ++direct)
  {
    FlowParameters p = s.flow;
    p.newton.direct_first = direct == 1;
    BinghamStokes flow(d, p);
    flow.set_uniform_rheology(eta, tau_y);
    flow.set_pipe_velocity({U, 0});
    const FlowSolveStats st = flow.solve();
    REQUIRE(st.converged);
    CHECK(st.final_parameter == Approx(s.flow.newton.regularization_parameter));
    N[direct] = -flow.pipe_force().reaction[0] / (tau_y * D);
    std::printf("%s: F/(tau_y D) = %.6f, %d Newton iterations, %d stages (%d "
                "rejected), %.2f s\n",
                direct ? "direct damped Newton" : "continuation only", N[direct],
                st.newton_iterations, st.stages, st.rejected_stages, st.seconds);
  }
  CHECK(N[0] == Approx(N[1]).epsilon(1e-6));
}

TEST_CASE("Eqs. (4)-(7): rheology fields on the 2D mesh follow p'(z) of the "
          "consolidation",
          "[rheology]")
{
  // Horsten's layer (Table 2 set 1) at t = 300 s, mapped onto a 2.0 x 1.2 m
  // tank whose free surface is the top of the layer.
  io::Scene scene = io::Scene::from_file(
      LIQUEPIPE_SOURCE_DIR "/demos/consolidation/horsten2016_sample2.toml");
  Reconsolidation1D c(MPI_COMM_SELF, io::read_consolidation_parameters(scene));
  c.advance_to(300.0);
  EnhancedBinghamParameters rp; // Table 3, flotation
  CHECK(rp.yield_stress_gain == Approx(1.2 / std::sqrt(3.0)).epsilon(1e-4));
  EnhancedBingham rheology(rp);

  Setup s = read("hydrostatics.toml"); // 2.0 x 1.2 m tank, D = 0.2 m
  meshing::Domain d = io::build_domain(MPI_COMM_SELF, s.domain);
  BinghamStokes flow(d, s.flow);
  const double surface = s.domain.tank.height;
  rheology.fill(c, surface, flow.viscosity(), flow.yield_stress());

  const auto x = flow.viscosity().function_space()->tabulate_dof_coordinates(false);
  std::span<const double> eta = flow.viscosity().x()->array();
  std::span<const double> tau = flow.yield_stress().x()->array();
  double worst = 0, p_max = 0;
  for (std::size_t i = 0; i < eta.size(); ++i)
  {
    const double z = surface - x[3 * i + 1];
    const double p = c.mean_effective_stress(z);
    p_max = std::max(p_max, p);
    worst = std::max({worst, std::abs(eta[i] - (2200 + 20 * p)),
                      std::abs(tau[i] - 0.6928 * p)});
  }
  std::printf("rheology at t = 300 s: p' up to %.1f Pa, eta up to %.0f Pa s; "
              "largest deviation from Eqs. (4)-(7) %.2e\n",
              p_max, 2200 + 20 * p_max, worst);
  CHECK(p_max > 1000); // the front has passed most of the layer by 300 s
  CHECK(worst <= 1e-9 * (2200 + 20 * p_max));
  // p' from Eq. (10) at a node depth equals the 1D solution there.
  const auto& zn = c.node_depths();
  const auto& un = c.nodal_excess_pore_pressure();
  const double gb = c.parameters().buoyant_unit_weight();
  for (std::size_t i = 0; i < zn.size(); i += 20)
    CHECK(c.mean_effective_stress(zn[i]) == Approx(gb * zn[i] - un[i]).margin(1e-9));
}

TEST_CASE("Mesh-size bound: the cell estimate of a tank and an annulus is "
          "within a factor 2 of the cells gmsh makes",
          "[flow][meshing]")
{
  // validate() refuses domains estimated above meshing::default_max_cells
  // (issue 11, bounded work); the estimate must track the real mesh, fine
  // pipes (many pipe edges, short grading) included.
  auto check = [](const meshing::Domain& d, double estimate, const std::string& what)
  {
    const double cells = d.mesh->topology().index_map(2)->size_global();
    INFO(what << ": " << cells << " cells, estimated " << estimate);
    CHECK(estimate >= 0.5 * cells);
    CHECK(estimate <= 2.0 * cells);
  };
  meshing::TankGeometry t;
  t.width = 4.0;
  t.height = 1.2;
  t.pipe_diameter = 0.2;
  t.pipe_x = 2.0;
  t.pipe_y = 0.5;
  t.far_size = 0.1;
  t.order = 2;
  for (int segments : {16, 48, 192})
    for (double grading : {0.0, 0.1, 1.0})
    {
      t.pipe_segments = segments;
      t.grading_distance = grading;
      for (bool half : {false, true})
      {
        t.half = half;
        check(meshing::build_tank(MPI_COMM_WORLD, t), meshing::estimate_cells(t),
              (half ? "half tank, " : "tank, ") + std::to_string(segments)
                  + " pipe edges, grading " + std::to_string(grading));
      }
    }
  // A backfilled trench (demos/plane_consolidation): its outline is a size
  // control of its own (trench.size, or max(pipe element, far_size/3)).
  {
    meshing::TankGeometry tr = t;
    tr.pipe_segments = 32;
    tr.grading_distance = 0.4;
    tr.far_size = 0.15;
    tr.trench.top_width = 1.2;
    tr.trench.bottom_width = 0.6;
    tr.trench.depth = 1.0;
    tr.trench.centre_x = tr.pipe_x;
    for (double size : {0.0, 0.02, 0.005})
      for (bool half : {false, true})
      {
        tr.half = half;
        tr.trench.size = size;
        check(meshing::build_tank(MPI_COMM_WORLD, tr), meshing::estimate_cells(tr),
              (half ? "half tank" : "tank") + std::string(" with a trench, trench.size ")
                  + std::to_string(size));
      }
    // The outline's size counts (issue 36, item 7: trench.size = 1e-5 was
    // estimated as without it and crashed gmsh, malloc(): invalid next
    // size): refused before gmsh runs, naming trench.size, its value and
    // the bound, with the finest size within it.
    tr.trench.size = 1e-5;
    CHECK(meshing::estimate_cells(tr) > meshing::default_max_cells);
    CHECK_THROWS_WITH(meshing::validate(tr), Catch::Contains("trench.size = 1e-05")
                                                 && Catch::Contains("250000 cells")
                                                 && Catch::Contains("is within the bound")
                                                 && Catch::Contains("--force"));
  }
  meshing::AnnulusGeometry a;
  a.inner_radius = 0.5;
  a.outer_radius = 10.0;
  a.inner_segments = 64;
  a.outer_size = 1.0;
  a.order = 2;
  check(meshing::build_annulus(MPI_COMM_WORLD, a), meshing::estimate_cells(a), "annulus");

  // And the bound itself: a pipe of 100 000 edges (in range) is refused at
  // once, naming the keys to coarsen.
  t.pipe_segments = 100000;
  t.grading_distance = 0;
  CHECK_THROWS_WITH(meshing::validate(t),
                    Catch::Contains("TankGeometry.pipe_segments")
                        && Catch::Contains("--force"));
  // Sizes beyond the domain (e.g. 1e300) are refused before gmsh sees them.
  t.pipe_segments = 48;
  t.grading_distance = 1e300;
  CHECK_THROWS_WITH(meshing::validate(t), Catch::Contains("TankGeometry.grading_distance"));
  t.grading_distance = 0;
  t.width = 1e300;
  CHECK_THROWS_WITH(meshing::validate(t), Catch::Contains("TankGeometry.width"));
  a.outer_size = 1e300;
  CHECK_THROWS_WITH(meshing::validate(a), Catch::Contains("AnnulusGeometry.outer_size"));
}
