// liquepipe — meshes where the error is, and Newton that starts close:
// adaptive meshes and mesh sequencing on the plastic-limit drag.
#include <flow/BinghamStokes.h>
#include <flow/MeshAdaptation.h>
#include <io/FlowScene.h>
#include <io/Scene.h>

#include "catch_dolfinx.h"
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

using namespace liquepipe;

namespace
{
const std::string demos = LIQUEPIPE_SOURCE_DIR "/demos/drag/";

/// The drag of the plastic-limit box at Bi = 1e4, m U/D = 100, converged in
/// the mesh: 12.02 tau_y D (issue 9: an augmented-Lagrangian solve on 344 k
/// unknowns brackets 12.00-12.06; liquepipe's adaptive ladder measured
/// 12.030, 12.026, 12.0235 on 52 k, 102 k, 141 k unknowns, demos/drag/README.md).
constexpr double converged = 12.02;

struct Box
{
  io::DomainSpec domain;
  FlowParameters flow;
  double eta, tau_y, U, D;
};

Box plastic_limit_box()
{
  // The uniform plastic-limit mesh of the earlier releases: 128 pipe edges,
  // far size 2 D (40 184 unknowns).
  io::Scene s = io::Scene::from_file(demos + "plastic_limit.toml");
  Box b;
  b.domain = io::read_domain(s);
  b.domain.tank.pipe_segments = 128;
  b.domain.tank.far_size = 2.0;
  b.flow = io::read_flow_parameters(s);
  b.flow.regularization_parameter = 100;
  b.flow.newton_rtol = 1e-9;
  b.D = b.domain.pipe_diameter();
  b.U = 1;
  b.eta = 1;
  b.tau_y = 1e4 * b.eta * b.U / b.D;
  return b;
}

double drag_of(const std::array<double, 2>& reaction, const Box& b)
{
  return -reaction[0] / (b.tau_y * b.D);
}
} // namespace

TEST_CASE("Mesh sequencing and adaptive meshes on the plastic-limit drag",
          "[adaptivity]")
{
  Box b = plastic_limit_box();
  const CaseSetup setup = [&](FlowSolver& f)
  {
    f.set_uniform_rheology(b.eta, b.tau_y);
    f.set_pipe_velocity({b.U, 0});
    f.set_regularization_parameter(b.flow.regularization_parameter);
  };
  const MeshBuilder build = [&](double factor, const SizeMap* map)
  { return io::build_domain(MPI_COMM_SELF, b.domain, factor, map); };
  const meshing::Domain uniform = io::build_domain(MPI_COMM_SELF, b.domain);

  // 1. Cold start on the uniform mesh with the default solver (exact Newton
  //    with line search; continuation as fallback).
  FlowParameters cold_parameters = b.flow;
  cold_parameters.linearization = Linearization::newton;
  BinghamStokes cold(uniform, cold_parameters);
  setup(cold);
  const FlowSolveStats cold_stats = cold.solve();
  REQUIRE(cold_stats.converged);
  const double F_cold = drag_of(cold.pipe_force().reaction, b);

  // 2. Mesh sequencing: one level 2x coarser first, then the primal-dual
  //    linearisation from the transferred state.
  FlowParameters pd = b.flow;
  pd.linearization = Linearization::primal_dual;
  MeshSequenceParameters seq;
  seq.coarse_levels = 1;
  SequencedSolve sequenced = solve_sequence(build, uniform, pd, seq, setup);
  REQUIRE(sequenced.converged);
  const double F_seq = drag_of(sequenced.levels.back().reaction, b);
  const int fine_iterations = sequenced.levels.back().stats.newton_iterations;
  std::printf("uniform mesh, %lld unknowns: cold start %d Newton iterations "
              "(%.1f s), F/(tau_y D) = %.9f; sequenced: %d on the fine level "
              "(+%d on the coarse), F/(tau_y D) = %.9f, relative difference %.1e\n",
              (long long)cold.num_dofs(), cold_stats.newton_iterations,
              cold_stats.seconds, F_cold, fine_iterations,
              sequenced.levels.front().stats.newton_iterations, F_seq,
              std::abs(F_seq / F_cold - 1));
  CHECK(cold_stats.newton_iterations >= 3 * fine_iterations);
  CHECK(std::abs(F_seq / F_cold - 1) <= 1e-8);

  // 3. Adaptive meshes from a coarse start (16 pipe edges, far size 8 D):
  //    the same accuracy as the uniform mesh with at least 4x fewer unknowns.
  Box start = b;
  start.domain.tank.pipe_segments = 16;
  start.domain.tank.far_size = 8.0;
  const MeshBuilder build_start = [&](double factor, const SizeMap* map)
  { return io::build_domain(MPI_COMM_SELF, start.domain, factor, map); };
  MeshSequenceParameters adapt;
  adapt.adapt_cycles = 4;
  adapt.repeat_final = 1;
  adapt.target_unknowns = 7000;
  adapt.sizes.exponent = 3;
  adapt.intermediate_rtol = 1e-2;
  adapt.sizes.min_size = std::numbers::pi / 100000;
  adapt.sizes.max_size = start.domain.tank.far_size;
  FlowParameters automatic = b.flow;
  automatic.linearization = Linearization::automatic;
  SequencedSolve adaptive = solve_sequence(
      build_start, io::build_domain(MPI_COMM_SELF, start.domain), automatic, adapt, setup);
  REQUIRE(adaptive.converged);
  const double F_adaptive = drag_of(adaptive.levels.back().reaction, b);
  const double N_uniform = double(cold.num_dofs());
  const double N_adaptive = double(adaptive.levels.back().unknowns);
  const double e_uniform = std::abs(F_cold / converged - 1);
  const double e_adaptive = std::abs(F_adaptive / converged - 1);
  std::printf("vs the converged %.2f: uniform %.0f unknowns %+.3f %%, adaptive "
              "(%zu meshes) %.0f unknowns %+.3f %%: %.1fx fewer unknowns "
              "(need >= 4) at %s accuracy\n",
              converged, N_uniform, 100 * (F_cold / converged - 1),
              adaptive.levels.size(), N_adaptive, 100 * (F_adaptive / converged - 1),
              N_uniform / N_adaptive, e_adaptive <= e_uniform ? "better" : "WORSE");
  CHECK(N_uniform >= 4 * N_adaptive);
  CHECK(e_adaptive <= e_uniform);
}
