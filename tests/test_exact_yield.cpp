// liquepipe — verification of the exact-yield (augmented Lagrangian, ALG2)
// flow solver: the rigid-plastic limit of a dragged pipe, the dissipation
// identity, true arrest of a pipe below the yield resistance, and the rise
// speed above it against the regularised solver.
#include <flow/AugmentedLagrangian.h>
#include <flow/BinghamStokes.h>
#include <flow/MeshAdaptation.h>
#include <scene/FlowScene.h>
#include <scene/Scene.h>
#include <pipe/PipeSoilInteraction.h>

#include "catch_dolfinx.h"
#include "flotation_case.h"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

using namespace liquepipe;

namespace
{
const std::string demos = LIQUEPIPE_SOURCE_DIR "/demos/drag/";
const double randolph_houlsby = 2 * std::numbers::pi + 4 * std::sqrt(2.0);

/// The flotation tests' coarse pipe-3 set-up with a weak soil (Bi >> 1 at
/// the speeds of interest) and no spring.
struct Case : testing::Case
{
  Case()
  {
    rheology.viscosity_liquefied = 20;
    pipe.stiffness = 0;
  }
};
using testing::steady_drag;
} // namespace

TEST_CASE("Exact yield: the rigid-plastic limit of a rough pipe dragged through "
          "a Bingham fluid, and the work balance",
          "[exact][plastic]")
{
  // The shipped scene as `drag` runs it: the regularised adaptive mesh
  // sequence, then ALG2 on its final mesh. ctest -L full: the sequence with
  // 4x the unknowns (91 k), checked against the drag converged in the mesh at
  // Bi = 1e4, 12.02 (test_adaptivity.cpp), and against the regularised solve
  // on the same mesh. Not against 11.94 within 0.5 %: at Bi = 1e4 the
  // converged drag itself is +0.67 % above the rigid-plastic limit (the
  // viscous share), and at Bi = 1e6 ALG2 did not converge in 5000
  // iterations on that mesh (demos/drag/README.md, "Exact yield").
  io::Scene scene = io::Scene::from_file(demos + "plastic_limit_exact.toml");
  io::DomainSpec spec = io::read_domain(scene);
  FlowParameters exact = io::read_flow_parameters(scene);
  io::FluidSpec fluid = io::read_fluid(scene);
  MeshSequenceParameters sequence = io::read_mesh_sequence(scene, spec);
  REQUIRE(exact.method == FlowMethod::augmented_lagrangian);
  FlowParameters regularized = exact;
  regularized.method = FlowMethod::regularized_newton;
  const bool full = std::getenv("LIQUEPIPE_FULL") != nullptr;
  if (full)
  {
    sequence.adapt_cycles += 2;
    sequence.target_unknowns *= 4;
  }
  const double D = spec.pipe_diameter(), U = 1.0, eta = fluid.viscosity;
  const double converged = 12.02;
  for (double Bi : {1e4})
  {
    const double tau_y = Bi * eta * U / D;
    const CaseSetup setup = [&](FlowSolver& f)
    {
      f.set_uniform_rheology(eta, tau_y);
      f.set_pipe_velocity({U, 0});
      f.set_regularization_parameter(regularized.newton.regularization_parameter);
    };
    const MeshBuilder build = [&](double factor, const SizeMap* map)
    { return io::build_domain(MPI_COMM_SELF, spec, factor, map); };
    SequencedSolve seq = solve_sequence(build, io::build_domain(MPI_COMM_SELF, spec),
                                        regularized, sequence, setup);
    REQUIRE(seq.converged);
    const double N_reg = -seq.flow->pipe_force().reaction[0] / (tau_y * D);
    AugmentedLagrangian alg(seq.domain, exact);
    setup(alg);
    const FlowSolveStats st = alg.solve();
    REQUIRE(st.converged);
    const double F = -alg.pipe_force().reaction[0];
    const double N = F / (tau_y * D);
    const double work = alg.dissipation();
    const double extent = alg.yielded_extent(seq.domain.pipe_centre) / D;
    std::printf("exact yield, plastic limit (%s mesh, %lld unknowns, Bi = %g): "
                "F/(tau_y D) = %.4f, %+.2f %% vs Randolph & Houlsby %.4f (tolerance "
                "1.5 %%), %+.2f %% vs the converged %.2f%s; regularised (m U/D = %g) "
                "on the same mesh %.4f (%+.3f %%%s); dissipation/(F U) - 1 = %.2e "
                "(tolerance 5e-3); %d ALG2 iterations, r = %.3g Pa s, %.1f s; yielded "
                "region within %.2f D of the pipe centre (tolerance 3 D)\n",
                full ? "refined" : "shipped", (long long)alg.num_dofs(), Bi, N,
                100 * (N / randolph_houlsby - 1), randolph_houlsby,
                100 * (N / converged - 1), converged, full ? " (tolerance 0.3 %)" : "",
                regularized.newton.regularization_parameter * U / D, N_reg,
                100 * (N / N_reg - 1), full ? ", tolerance 0.1 %" : "",
                work / (F * U) - 1, st.newton_iterations, st.augmentation, st.seconds,
                extent);
    CHECK(std::abs(N / randolph_houlsby - 1) <= 0.015);
    if (full)
    {
      CHECK(std::abs(N / converged - 1) <= 0.003);
      CHECK(std::abs(N / N_reg - 1) <= 0.001);
    }
    CHECK(std::abs(work / (F * U) - 1) <= 5e-3);
    // Exact plugs: the mechanism is local (Randolph & Houlsby: the slip
    // lines reach about 1.5 D from the centre); the rest of the 40 D box is
    // rigid, d = 0 exactly (a regularised fluid flows everywhere).
    CHECK(extent > 0.5);
    CHECK(extent < 3.0);
  }
}

TEST_CASE("Exact yield: a pipe below its yield resistance does not move, above "
          "it rises at the regularised solver's speed",
          "[exact][yield]")
{
  Case c;
  c.flow.method = FlowMethod::augmented_lagrangian;
  // The yield resistance F_y = lim drag(U -> 0+) of the exact-yield fluid,
  // from a steady solve at a speed where the viscous drag is negligible
  // (eta U/D = 1e-5 tau_y here); it is proportional to tau_y.
  const double tau_probe = 100;
  c.rheology.yield_stress_liquefied = tau_probe;
  auto probe = c.make();
  const double F_rest = probe->steady_force({0, 0}).reaction[1];
  const double k = steady_drag(*probe, 1e-5, F_rest) / (tau_probe * 0.2);
  probe.reset();
  const double net = F_rest + c.pipe.weight()[1]; // buoyancy - weight [N/m]
  std::printf("exact yield: F_y/(tau_y D) = %.5f; net buoyancy %.4f N/m\n", k, net);

  SECTION("20 % below: the pipe is held, v = 0 (regularised: 6.85e-6 m/s creep "
          "at m = 1e5 s)")
  {
    c.rheology.yield_stress_liquefied = net / (0.8 * k * 0.2);
    c.run.end_time = 1.0;
    auto sim = c.make();
    double v_max = 0;
    int held = 0, steps = 0;
    while (!sim->finished())
    {
      StepRecord r = sim->step();
      v_max = std::max(v_max, std::abs(r.v[1]));
      held += r.arrested;
      ++steps;
    }
    const auto& a = c.flow.augmented;
    const double resolution = a.tolerance * a.reference_shear_rate * 0.2;
    std::printf("exact yield, 0.8 F_y: max |v| = %.3e m/s (solver resolution %.1e "
                "m/s), held rigidly in %d of %d steps\n",
                v_max, resolution, held, steps);
    CHECK(v_max <= resolution);
    CHECK(held == steps);
  }
  SECTION("20 % above: the rise speed of the regularised solver at m = 1e6 s within 1 %")
  {
    c.rheology.yield_stress_liquefied = net / (1.2 * k * 0.2);
    c.run.end_time = 0.2;
    c.run.initial_step = 0.01;
    auto sim = c.make();
    const double v_exact = sim->step().v[1]; // quasi-static: the first step is steady
    Case g = c;
    g.flow.method = FlowMethod::regularized_newton;
    g.flow.newton.regularization_parameter = 1e6;
    auto reg = g.make();
    const double v_reg = reg->step().v[1];
    std::printf("exact yield, 1.2 F_y: rise speed %.6e m/s, regularised (m = 1e6 s) "
                "%.6e m/s: %+.3f %% (tolerance 1 %%)\n",
                v_exact, v_reg, 100 * (v_exact / v_reg - 1));
    CHECK(v_exact > 0);
    CHECK(std::abs(v_exact / v_reg - 1) < 0.01);
    CHECK_FALSE(sim->arrest_time() >= 0);
  }
}
