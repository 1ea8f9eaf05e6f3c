// liquepipe — verification of the exact-yield interior-point flow solver
// (issue 22): the rigid-plastic limit of a dragged pipe against Randolph &
// Houlsby and against ALG2 on the same mesh, the dissipation identity, the
// plugs, and iteration counts flat in the Bingham number.
#include <flow/AugmentedLagrangian.h>
#include <flow/InteriorPoint.h>
#include <flow/MeshAdaptation.h>
#include <scene/FlowScene.h>
#include <scene/Scene.h>

#include "catch_dolfinx.h"
#include <cmath>
#include <cstdlib>
#include <vector>
#include <cstdio>
#include <numbers>
#include <string>

using namespace liquepipe;

namespace
{
const std::string demos = LIQUEPIPE_SOURCE_DIR "/demos/drag/";
const double randolph_houlsby = 2 * std::numbers::pi + 4 * std::sqrt(2.0);
} // namespace

TEST_CASE("Interior point: the rigid-plastic limit of a rough pipe, against "
          "Randolph & Houlsby and ALG2 on the same mesh; the work balance; plugs",
          "[interior_point][plastic]")
{
  // The shipped plastic-limit scene's adaptive mesh (the regularised
  // sequence, as `drag` builds it), then ALG2 and the interior point on it.
  io::Scene scene = io::Scene::from_file(demos + "plastic_limit_exact.toml");
  io::DomainSpec spec = io::read_domain(scene);
  FlowParameters exact = io::read_flow_parameters(scene);
  io::FluidSpec fluid = io::read_fluid(scene);
  MeshSequenceParameters sequence = io::read_mesh_sequence(scene, spec);
  FlowParameters regularized = exact;
  regularized.method = FlowMethod::regularized_newton;
  const double D = spec.pipe_diameter(), U = 1.0, eta = fluid.viscosity;
  const double Bi = 1e4, tau_y = Bi * eta * U / D;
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
  AugmentedLagrangian alg(seq.domain, exact);
  setup(alg);
  const FlowSolveStats sa = alg.solve();
  REQUIRE(sa.converged);
  const double N_alg = -alg.pipe_force().reaction[0] / (tau_y * D);

  InteriorPoint ip(seq.domain, exact);
  setup(ip);
  const FlowSolveStats st = ip.solve();
  REQUIRE(st.converged);
  const double F = -ip.pipe_force().reaction[0];
  const double N = F / (tau_y * D);
  const double work = ip.dissipation();
  const double extent = ip.yielded_extent(seq.domain.pipe_centre) / D;
  std::printf("interior point, plastic limit (%lld unknowns, Bi = %g): F/(tau_y D) = %.5f, "
              "%+.3f %% vs Randolph & Houlsby %.4f (tolerance 1 %%), %+.4f %% vs ALG2 %.5f "
              "(tolerance 0.1 %%); dissipation/(F U) - 1 = %.2e (tolerance 1e-4); %d "
              "iterations (ALG2 %d), %.2f s (ALG2 %.2f s); yielded within %.2f D (tolerance "
              "3 D)\n",
              (long long)ip.num_dofs(), Bi, N, 100 * (N / randolph_houlsby - 1),
              randolph_houlsby, 100 * (N / N_alg - 1), N_alg, work / (F * U) - 1,
              st.newton_iterations, sa.newton_iterations, st.seconds, sa.seconds, extent);
  CHECK(std::abs(N / randolph_houlsby - 1) <= 0.01);
  CHECK(std::abs(N / N_alg - 1) <= 1e-3);
  CHECK(std::abs(work / (F * U) - 1) <= 1e-4);
  CHECK(extent > 0.5);
  CHECK(extent < 3.0);
}

TEST_CASE("Interior point: iterations from rest flat in the Bingham number and the "
          "mesh size",
          "[interior_point][iterations]")
{
  // The 40 D box of the plastic-limit scene, meshes adapted (regularised
  // sequence at Bi = 1e4) to about 4 k and 20 k unknowns (ctest -L full:
  // also 90 k); on each, the interior point from rest for Bi = 1 ... 1e4.
  io::Scene scene = io::Scene::from_file(demos + "plastic_limit_exact.toml");
  io::DomainSpec spec = io::read_domain(scene);
  FlowParameters p = io::read_flow_parameters(scene);
  FlowParameters regularized = p;
  regularized.method = FlowMethod::regularized_newton;
  const double D = spec.pipe_diameter(), U = 1.0, eta = io::read_fluid(scene).viscosity;
  std::vector<int> targets = {4000, 20000};
  if (std::getenv("LIQUEPIPE_FULL"))
    targets.push_back(90000);
  int worst = 0;
  for (int target : targets)
  {
    MeshSequenceParameters sequence = io::read_mesh_sequence(scene, spec);
    sequence.target_unknowns = target;
    if (target > 20000)
      sequence.adapt_cycles += 2;
    const CaseSetup adapt_at = [&](FlowSolver& f)
    {
      f.set_uniform_rheology(eta, 1e4 * eta * U / D);
      f.set_pipe_velocity({U, 0});
      f.set_regularization_parameter(regularized.newton.regularization_parameter);
    };
    const MeshBuilder build = [&](double factor, const SizeMap* map)
    { return io::build_domain(MPI_COMM_SELF, spec, factor, map); };
    SequencedSolve seq = solve_sequence(build, io::build_domain(MPI_COMM_SELF, spec),
                                        regularized, sequence, adapt_at);
    REQUIRE(seq.converged);
    for (double Bi : {1.0, 10.0, 100.0, 1e3, 1e4})
    {
      InteriorPoint ip(seq.domain, p);
      ip.set_uniform_rheology(eta, Bi * eta * U / D);
      ip.set_pipe_velocity({U, 0});
      const FlowSolveStats st = ip.solve();
      const double N = -ip.pipe_force().reaction[0] / (Bi * eta * U);
      std::printf("interior point from rest, %6lld unknowns, Bi = %-6g: %2d iterations, %s, "
                  "F/(tau_y D) = %.4f, %.2f s\n",
                  (long long)ip.num_dofs(), Bi, st.newton_iterations,
                  st.converged ? "converged" : st.message.c_str(), N, st.seconds);
      CHECK(st.converged);
      worst = std::max(worst, st.newton_iterations);
    }
  }
  std::printf("interior point: at most %d iterations (tolerance 60)\n", worst);
  CHECK(worst <= 60);
}
