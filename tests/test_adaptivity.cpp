// liquepipe — meshes where the error is, and Newton that starts close:
// adaptive meshes and mesh sequencing on the plastic-limit drag.
#include <flow/BinghamStokes.h>
#include <flow/MeshAdaptation.h>
#include <scene/FlowScene.h>
#include <scene/Scene.h>
#include <common/Reproducibility.h>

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
  b.flow.newton.regularization_parameter = 100;
  b.flow.newton.rtol = 1e-9;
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

/// The margin by which the adaptive sequence must beat the uniform mesh:
/// 3x the scatter of its result under a different start (0.047 points over
/// pipe_segments 14-18, test [adaptivity_scatter]).
constexpr double scatter_margin = 0.0015;

struct Adaptive
{
  std::int64_t unknowns = 0;
  double F = 0, error = 0; ///< F/(tau_y D), and relative to `converged`
  int meshes = 0;
};

/// The adaptive sequence of the test: from a coarse start (`segments` pipe
/// edges, far size 8 D) in 4 cycles to about 9 500 unknowns, the last one at
/// the target size; exponent 4, the default size ladder and gradation limit.
Adaptive adaptive_plastic_limit(const Box& b, int segments, double perturbation = 0,
                                std::uint64_t seed = 0)
{
  const CaseSetup setup = [&](FlowSolver& f)
  {
    f.set_uniform_rheology(b.eta, b.tau_y);
    f.set_pipe_velocity({b.U, 0});
    f.set_regularization_parameter(b.flow.newton.regularization_parameter);
  };
  Box start = b;
  start.domain.tank.pipe_segments = segments;
  start.domain.tank.far_size = 8.0;
  const MeshBuilder build = [&](double factor, const SizeMap* map)
  { return io::build_domain(MPI_COMM_SELF, start.domain, factor, map); };
  MeshSequenceParameters adapt;
  adapt.adapt_cycles = 4;
  adapt.repeat_final = 1;
  adapt.target_unknowns = 9500;
  adapt.sizes.exponent = 4;
  adapt.intermediate_rtol = 1e-2;
  adapt.sizes.min_size = std::numbers::pi / 100000;
  adapt.sizes.max_size = start.domain.tank.far_size;
  adapt.sizes.indicator_perturbation = perturbation;
  adapt.sizes.perturbation_seed = seed;
  FlowParameters automatic = b.flow;
  automatic.newton.linearization = Linearization::automatic;
  SequencedSolve s = solve_sequence(build, io::build_domain(MPI_COMM_SELF, start.domain),
                                    automatic, adapt, setup);
  REQUIRE(s.converged);
  Adaptive a;
  a.unknowns = s.levels.back().unknowns;
  a.F = drag_of(s.levels.back().reaction, b);
  a.error = a.F / converged - 1;
  a.meshes = int(s.levels.size());
  return a;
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
    f.set_regularization_parameter(b.flow.newton.regularization_parameter);
  };
  const MeshBuilder build = [&](double factor, const SizeMap* map)
  { return io::build_domain(MPI_COMM_SELF, b.domain, factor, map); };
  const meshing::Domain uniform = io::build_domain(MPI_COMM_SELF, b.domain);

  // 1. Cold start on the uniform mesh with the default solver (exact Newton
  //    with line search; continuation as fallback).
  FlowParameters cold_parameters = b.flow;
  cold_parameters.newton.linearization = Linearization::newton;
  // Newton's path alone in 1. and 2.: no chord iterations, which reuse the
  // last factors at ~0.15 of an iteration's cost, so that a count mixes two
  // kinds. (With the shipped chord settings: 44 factorisations cold, 17 on
  // the fine level; with the earlier 1e-3 / 0.1 ones, 47 and 14.)
  cold_parameters.newton.chord_switch = 0;
  BinghamStokes cold(uniform, cold_parameters);
  setup(cold);
  const FlowSolveStats cold_stats = cold.solve();
  REQUIRE(cold_stats.converged);
  const double F_cold = drag_of(cold.pipe_force().reaction, b);

  // 2. Mesh sequencing: one level 2x coarser first, then the primal-dual
  //    linearisation from the transferred state.
  FlowParameters pd = b.flow;
  pd.newton.linearization = Linearization::primal_dual;
  pd.newton.chord_switch = 0;
  MeshSequenceParameters seq;
  seq.coarse_levels = 1;
  SequencedSolve sequenced = solve_sequence(build, uniform, pd, seq, setup);
  REQUIRE(sequenced.converged);
  const double F_seq = drag_of(sequenced.levels.back().reaction, b);
  const FlowSolveStats& fine = sequenced.levels.back().stats;
  std::printf("uniform mesh, %lld unknowns: cold start %d Newton iterations, %d of them "
              "factorised (%.1f s), F/(tau_y D) = %.9f; sequenced: %d on the fine level, "
              "%d factorised (+%d on the coarse), F/(tau_y D) = %.9f, relative difference %.1e\n",
              (long long)cold.num_dofs(), cold_stats.newton_iterations,
              cold_stats.factorizations, cold_stats.seconds, F_cold, fine.newton_iterations,
              fine.factorizations, sequenced.levels.front().stats.newton_iterations, F_seq,
              std::abs(F_seq / F_cold - 1));
  // (51 against 17: the bound is met exactly. The counts were the same
  // with OpenBLAS's SkylakeX, Sandybridge and Prescott kernels forced on
  // this machine, OPENBLAS_CORETYPE; issue 22's fourth round.)
  CHECK(cold_stats.newton_iterations >= 3 * fine.newton_iterations);
  CHECK(std::abs(F_seq / F_cold - 1) <= 1e-8);

  // 3. Adaptive meshes from a coarse start (16 pipe edges, far size 8 D):
  //    at least 4x fewer unknowns than the uniform mesh at a better accuracy,
  //    by a margin 3x the scatter that test [adaptivity_scatter] measures
  //    (0.047 percentage points over pipe_segments 14-18 at the start).
  const Adaptive a = adaptive_plastic_limit(b, 16);
  const double N_uniform = double(cold.num_dofs());
  const double e_uniform = std::abs(F_cold / converged - 1);
  std::printf("vs the converged %.2f: uniform %.0f unknowns %+.3f %%, adaptive "
              "(%d meshes) %lld unknowns %+.3f %%: %.2fx fewer unknowns (need >= 4) "
              "at %.3f %% better accuracy (need >= the margin %.2f %%)\n",
              converged, N_uniform, 100 * (F_cold / converged - 1), a.meshes,
              (long long)a.unknowns, 100 * a.error, N_uniform / double(a.unknowns),
              100 * (e_uniform - std::abs(a.error)), 100 * scatter_margin);
  CHECK(N_uniform >= 4 * double(a.unknowns));
  CHECK(std::abs(a.error) + scatter_margin <= e_uniform);
}

TEST_CASE("The adaptive sequence is robust: round-off does not change the mesh, "
          "a different start changes the drag by less than the margin",
          "[adaptivity_scatter]")
{
  Box b = plastic_limit_box();
  const Adaptive base = adaptive_plastic_limit(b, 16);
  std::printf("start 16 pipe edges: %lld unknowns, F/(tau_y D) %.12f (%+.4f %%)\n",
              (long long)base.unknowns, base.F, 100 * base.error);
  // Round-off: two BLAS threads inside MUMPS (other factor bits), and the
  // indicator perturbed by 1e-10 relative (three seeds): the same mesh and
  // the same drag to round-off (before the size ladder and the gradation
  // limit: 8 169 / 8 741 / 9 439 / 8 500 unknowns and +0.85 / +0.82 /
  // +0.80 / +0.96 %, demos/drag/README.md).
  const int threads = set_blas_threads(2);
  const Adaptive two_threads = adaptive_plastic_limit(b, 16);
  set_blas_threads(std::max(threads, 1));
  std::printf("2 BLAS threads: %lld unknowns, %+.4f %%\n", (long long)two_threads.unknowns,
              100 * two_threads.error);
  CHECK(two_threads.unknowns == base.unknowns);
  CHECK(std::abs(two_threads.F / base.F - 1) <= 1e-10);
  for (std::uint64_t seed : {1, 2, 3})
  {
    const Adaptive p = adaptive_plastic_limit(b, 16, 1e-10, seed);
    std::printf("indicator x (1 + 1e-10 u), seed %d: %lld unknowns, %+.4f %%\n", int(seed),
                (long long)p.unknowns, 100 * p.error);
    CHECK(p.unknowns == base.unknowns);
    CHECK(std::abs(p.F / base.F - 1) <= 1e-10);
  }
  // A different start (pipe_segments +-1): another mesh, the same accuracy
  // class: within half the margin that flow.adaptivity asserts (measured
  // 0.004 / 0.033 percentage points).
  for (int segments : {15, 17})
  {
    const Adaptive p = adaptive_plastic_limit(b, segments);
    std::printf("start %d pipe edges: %lld unknowns, %+.4f %% (%+.4f points from 16)\n",
                segments, (long long)p.unknowns, 100 * p.error,
                100 * (p.error - base.error));
    CHECK(std::abs(p.error - base.error) <= scatter_margin / 2);
    CHECK(std::abs(double(p.unknowns) / double(base.unknowns) - 1) <= 0.1);
  }
}

