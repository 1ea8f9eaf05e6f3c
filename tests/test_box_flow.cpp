// liquepipe — the 3D pipe in a box (issue 38): the plane-strain limit
// against the 2D solver, the symmetry planes, the end effect, the
// iterative solver against the direct one.
#include <flow/BinghamStokes.h>
#include <flow/AugmentedLagrangian3D.h>
#include <flow/BinghamStokes3D.h>
#include <meshing/PipeBox.h>
#include <meshing/PipeMeshes.h>

#include "catch_dolfinx.h"
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace liquepipe;

namespace
{
constexpr double D = 0.03;     // pipe diameter [m]
constexpr double eta = 1.0;    // [Pa s]
constexpr double speed = 0.01; // [m/s]

/// The cross-section shared by the 2D tank and the 3D box: the pipe at
/// mid-height of a 0.3 m x 0.24 m section (walls 5 D from the pipe).
meshing::BoxGeometry section(int segments)
{
  meshing::BoxGeometry g;
  g.width = 0.3;
  g.height = 0.24;
  g.pipe_x = 0.15;
  g.pipe_y = 0.12;
  g.pipe_diameter = D;
  g.pipe_segments = segments;
  g.far_size = 0.03;
  g.grading_distance = 0.1;
  return g;
}

/// tau_y for a Bingham number Bi = tau_y D / (eta U).
double yield_stress(double bingham) { return bingham * eta * speed / D; }

/// Papanastasiou m with m U / D = 100 (as the 2D benchmark box40_bi100).
constexpr double m = 100 * D / speed;

/// The 2D drag per metre on the same section (weightless), by `method`.
double drag_2d(int segments, double bingham,
               FlowMethod method = FlowMethod::regularized_newton)
{
  const meshing::BoxGeometry b = section(segments);
  meshing::TankGeometry t;
  t.width = b.width;
  t.height = b.height;
  t.pipe_x = b.pipe_x;
  t.pipe_y = b.pipe_y;
  t.pipe_diameter = D;
  t.pipe_segments = segments;
  t.far_size = b.far_size;
  t.grading_distance = b.grading_distance;
  FlowParameters p;
  p.density = 0;
  p.newton.regularization_parameter = m;
  p.method = method;
  auto flow = make_flow_solver(meshing::build_tank(MPI_COMM_WORLD, t), p);
  flow->set_uniform_rheology(eta, yield_stress(bingham));
  flow->set_pipe_velocity({speed, 0});
  REQUIRE(flow->solve().converged);
  const double F = -flow->pipe_force().reaction[0];
  std::printf("2D section, %d pipe edges, Bi = %g, %s: %lld unknowns, drag %.6g N/m\n", segments,
              bingham, std::string(flow_method_traits(method).key).c_str(),
              static_cast<long long>(flow->num_dofs()), F);
  return F;
}

struct Result3D
{
  double drag;      ///< on the whole pipe [N]
  double per_metre; ///< drag / pipe length [N/m]
  std::int64_t unknowns;
  Flow3DStats stats;
  std::vector<ForceSlice> profile;
  double rigid = -1; ///< ALG2: the fraction of strain points with d = 0 exactly
};

Result3D drag_3d(const meshing::BoxGeometry& g, double bingham, EndWalls walls,
                 const LinearSolverParameters& linear = {},
                 SurfaceCondition surface = SurfaceCondition::traction_free,
                 FlowMethod method = FlowMethod::regularized_newton)
{
  const auto start = std::chrono::steady_clock::now();
  Flow3DParameters p;
  p.method = method;
  p.density = 0;
  p.regularization_parameter = m;
  p.end_walls = walls;
  p.linear = linear;
  p.surface = surface;
  auto flow = make_box_flow(meshing::build_box(MPI_COMM_WORLD, g), p);
  flow->set_uniform_rheology(eta, yield_stress(bingham));
  flow->set_pipe_velocity({speed, 0});
  Result3D r;
  r.stats = flow->solve();
  r.drag = -flow->pipe_force()[0];
  r.per_metre = r.drag / g.pipe_length;
  r.unknowns = flow->num_dofs();
  r.profile = flow->force_profile(6);
  if (const auto* alg2 = dynamic_cast<const AugmentedLagrangian3D*>(flow.get()))
    r.rigid = alg2->rigid_fraction();
  const double seconds
      = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("3D box %g x %g x %g, pipe %g m%s%s, %d edges, Bi = %g, %s: %lld unknowns, drag "
              "%.6g N = %.6g N/m, %d %s, %lld Krylov iterations, %.1f s\n",
              g.width, g.height, g.length, g.pipe_length, g.half_length ? ", half length" : "",
              walls == EndWalls::slip ? ", slip ends" : ", no-slip ends", g.pipe_segments,
              bingham, to_string(linear.method).c_str(), static_cast<long long>(r.unknowns),
              r.drag, r.per_metre, r.stats.newton_iterations,
              std::string(flow_method_traits(method).iterations).c_str(), static_cast<long long>(r.stats.krylov_iterations), seconds);
  return r;
}

/// The plane-strain slab: the section, a pipe spanning `thickness`.
/// Extruded in `layers` layers of prisms (each cut into three tetrahedra),
/// so that the 3D mesh has the 2D mesh's cross-section.
meshing::BoxGeometry slab(int segments, double thickness, int layers = 1)
{
  meshing::BoxGeometry g = section(segments);
  g.length = thickness;
  g.pipe_length = thickness;
  g.layers = layers;
  return g;
}
} // namespace

TEST_CASE("Plane-strain limit: a pipe spanning a slab with slip end walls gives the 2D "
          "drag per metre",
          "[box][plane_strain]")
{
  for (double bingham : {0.0, 100.0})
  {
    const double F2 = drag_2d(24, bingham);
    const Result3D r = drag_3d(slab(24, 0.004), bingham, EndWalls::slip);
    std::printf("plane-strain limit, Bi = %g: 3D/2D - 1 = %+.3e\n", bingham,
                r.per_metre / F2 - 1);
    CHECK(std::abs(r.per_metre / F2 - 1) < 0.005);
  }
}

TEST_CASE("Plane-strain limit by ALG2 (exact yield): the slab gives the 2D drag per metre",
          "[box][plane_strain_alg2]")
{
  for (double bingham : {0.0, 100.0})
  {
    const double F2 = drag_2d(24, bingham, FlowMethod::augmented_lagrangian);
    const Result3D r = drag_3d(slab(24, 0.004), bingham, EndWalls::slip, {},
                               SurfaceCondition::traction_free, FlowMethod::augmented_lagrangian);
    std::printf("plane-strain limit by ALG2, Bi = %g: 3D/2D - 1 = %+.3e, rigid fraction %.3f\n",
                bingham, r.per_metre / F2 - 1, r.rigid);
    CHECK(std::abs(r.per_metre / F2 - 1) < 0.005);
    // Exact yield: no plug without a yield stress, true plugs (d = 0
    // exactly) at Bi = 100.
    if (bingham == 0)
      CHECK(r.rigid == 0);
    else
      CHECK(r.rigid > 0.05);
  }
}

/// A finite pipe, half of it (the mid-length plane z = 0 a symmetry
/// plane): 0.3 m of pipe in a box 0.6 m long, modelled as 0.15 m of pipe in
/// 0.3 m of box, no-slip end walls.
meshing::BoxGeometry finite_pipe(int segments)
{
  meshing::BoxGeometry g = section(segments);
  g.length = 0.6;
  g.pipe_length = 0.3;
  g.half_length = true;
  return g;
}

/// The CI-sized finite pipe: a section 0.2 m x 0.16 m (walls 3 D from the
/// pipe), 0.15 m of pipe in a box 0.3 m long, its half modelled; coarse
/// (far_size 0.04 m), with FAR overriding the far size.
meshing::BoxGeometry small_finite_pipe(int segments)
{
  meshing::BoxGeometry g = section(segments);
  g.width = 0.2;
  g.height = 0.16;
  g.pipe_x = 0.1;
  g.pipe_y = 0.08;
  g.far_size = std::getenv("FAR") ? std::stod(std::getenv("FAR")) : 0.04;
  g.grading_distance = 0.06;
  g.length = 0.3;
  g.pipe_length = 0.15;
  g.half_length = true;
  return g;
}

LinearSolverParameters iterative()
{
  LinearSolverParameters p;
  p.method = LinearMethod::iterative;
  return p;
}

/// Iterative against direct on `g` at each Bingham number.
void check_iterative_equals_direct(const meshing::BoxGeometry& g, std::vector<double> bingham,
                                   FlowMethod method = FlowMethod::regularized_newton)
{
  // FGMRES to 1e-10 of the first residual at the end, Newton to a full
  // increment below 1e-9 of the solution: the drag agrees within 1e-7
  // (measured: 7e-9 Newtonian, 1e-10 at Bi = 10).
  for (double bi : bingham)
  {
    const auto surface = SurfaceCondition::traction_free;
    const Result3D direct = drag_3d(g, bi, EndWalls::no_slip, {}, surface, method);
    const Result3D krylov = drag_3d(g, bi, EndWalls::no_slip, iterative(), surface, method);
    std::printf("finite pipe, Bi = %g, %s: iterative/direct - 1 = %+.3e, %.0f Krylov iterations "
                "per %s iteration\n",
                bi, std::string(flow_method_traits(method).key).c_str(),
                krylov.drag / direct.drag - 1,
                double(krylov.stats.krylov_iterations) / krylov.stats.newton_iterations,
                std::string(flow_method_traits(method).iterations).c_str());
    CHECK(std::abs(krylov.drag / direct.drag - 1) < 1e-7);
    CHECK(krylov.stats.krylov_iterations > krylov.stats.newton_iterations);
  }
}

/// Krylov iterations per Newton iteration on three meshes of the family
/// `geometry(segments)`: within +-30 % of their mean.
template <typename Geometry>
void check_iterations_flat(Geometry geometry, std::vector<int> segments, double bingham,
                           FlowMethod method = FlowMethod::regularized_newton)
{
  std::vector<double> per_solve;
  for (int n : segments)
  {
    const Result3D r = drag_3d(geometry(n), bingham, EndWalls::no_slip, iterative(),
                               SurfaceCondition::traction_free, method);
    per_solve.push_back(double(r.stats.krylov_iterations) / r.stats.newton_iterations);
  }
  const auto [low, high] = std::minmax_element(per_solve.begin(), per_solve.end());
  double mean = 0;
  for (double k : per_solve)
    mean += k / per_solve.size();
  std::printf("finite pipe, Bi = %g, %s: Krylov iterations per %s iteration over the "
              "refinements %.1f .. %.1f\n",
              bingham, std::string(flow_method_traits(method).key).c_str(),
              std::string(flow_method_traits(method).iterations).c_str(), *low, *high);
  CHECK(*high < 1.3 * mean);
  CHECK(*low > 0.7 * mean);
}

TEST_CASE("Finite pipe: the iterative solve equals the direct one", "[box][iterative]")
{
  check_iterative_equals_direct(small_finite_pipe(10), {0.0, 10.0});
}

TEST_CASE("Finite pipe: the iterative solve equals the direct one, larger and at Bi = 100",
          "[box][iterative_full]")
{
  check_iterative_equals_direct(small_finite_pipe(10), {100.0});
  check_iterative_equals_direct(finite_pipe(12), {0.0, 10.0});
}

TEST_CASE("Finite pipe: Krylov iterations flat over three refinements", "[box][iterations]")
{
  // Newtonian (one tight FGMRES solve) on three meshes, the mesh size
  // halved from the first to the last.
  check_iterations_flat(
      [](int n)
      {
        meshing::BoxGeometry g = small_finite_pipe(n);
        g.far_size *= 12.0 / n;
        return g;
      },
      {12, 16, 24}, 0.0);
}

TEST_CASE("Finite pipe: Krylov iterations flat over three refinements at Bi = 10 and 100",
          "[box][iterations_full]")
{
  for (double bingham : {10.0, 100.0})
    check_iterations_flat(finite_pipe, {12, 16, 24}, bingham);
}

TEST_CASE("Finite pipe by ALG2: the iterative solve equals the direct one", "[box][alg2_iterative]")
{
  // The Stokes operator of ALG2 (viscosity r) is built once per solve: one
  // preconditioned FGMRES solve per iteration, from the last correction
  // scaled. Newtonian (r = 0.3 eta) and Bi = 10.
  check_iterative_equals_direct(small_finite_pipe(10), {0.0, 10.0},
                                FlowMethod::augmented_lagrangian);
}

TEST_CASE("Finite pipe by ALG2: the iterative solve equals the direct one at Bi = 100",
          "[box][alg2_iterative_full]")
{
  check_iterative_equals_direct(small_finite_pipe(10), {100.0}, FlowMethod::augmented_lagrangian);
}

TEST_CASE("Finite pipe by ALG2: Krylov iterations per Stokes solve flat over three refinements",
          "[box][alg2_iterations]")
{
  // The operator is Stokes with the uniform viscosity r whatever the Bingham
  // number (r = 0.3 (eta + tau_y / gamma_ref)): its first 20 solves at
  // Bi = 10, the mesh size halved from the first mesh to the last.
  constexpr int solves = 20;
  std::vector<double> per_solve;
  for (int n : {12, 16, 24})
  {
    meshing::BoxGeometry g = small_finite_pipe(n);
    g.far_size *= 12.0 / n;
    Flow3DParameters p;
    p.method = FlowMethod::augmented_lagrangian;
    p.density = 0;
    p.linear = iterative();
    p.augmented.max_iterations = solves;
    AugmentedLagrangian3D flow(meshing::build_box(MPI_COMM_WORLD, g), p);
    flow.set_uniform_rheology(eta, yield_stress(10));
    flow.set_pipe_velocity({speed, 0});
    CHECK_THROWS_WITH(flow.solve(), Catch::Contains("augmented_lagrangian.max_iterations"));
    CHECK(flow.operator_builds() == 1);
    per_solve.push_back(double(flow.krylov_iterations()) / solves);
    std::printf("ALG2 operator, %d pipe edges, %lld unknowns: %.1f Krylov iterations per solve\n",
                n, static_cast<long long>(flow.num_dofs()), per_solve.back());
  }
  const auto [low, high] = std::minmax_element(per_solve.begin(), per_solve.end());
  const double mean = (per_solve[0] + per_solve[1] + per_solve[2]) / 3;
  CHECK(*high < 1.3 * mean);
  CHECK(*low > 0.7 * mean);
}

TEST_CASE("Symmetry planes: the half and the quarter model give the whole pipe's force",
          "[box][symmetry]")
{
  // The finite pipe moved vertically (both planes hold for vertical
  // motion), modelled whole, as the half z >= 0 and as the quarter z >= 0,
  // x >= pipe_x; the force is multiplied back. The meshes differ (each is
  // meshed on its own part), so the forces agree to the discretisation,
  // not to round-off. Newton and ALG2 at Bi = 10.
  auto force = [](bool half_length, bool half_width, FlowMethod method)
  {
    meshing::BoxGeometry g = small_finite_pipe(10);
    if (std::getenv("N"))
      g = small_finite_pipe(std::stoi(std::getenv("N")));
    g.half_length = half_length; // length and pipe_length are the whole box's and pipe's
    g.half_width = half_width;
    Flow3DParameters p;
    p.method = method;
    p.density = 0;
    p.regularization_parameter = m;
    auto flow = make_box_flow(meshing::build_box(MPI_COMM_WORLD, g), p);
    flow->set_uniform_rheology(eta, yield_stress(10));
    flow->set_pipe_velocity({0, speed});
    REQUIRE(flow->solve().converged);
    const auto F = flow->pipe_force();
    std::printf("vertical motion, %s, %s%s: %lld unknowns, F = (%.3e, %.6g) N\n",
                std::string(flow_method_traits(method).key).c_str(),
                half_length ? "half length" : "whole length", half_width ? ", half width" : "",
                static_cast<long long>(flow->num_dofs()), F[0], F[1]);
    return F;
  };
  //
  // Measured (Newton; half and quarter against whole): -0.44 % and -1.44 %
  // on this mesh, +0.07 % and -0.67 % on a finer one (N=14 FAR=0.025,
  // 41 k unknowns whole), whose force is itself 4.3 % lower: the gaps are
  // the meshes' discretisation error and shrink with it. A wrong mirror
  // factor or a symmetry plane holding the wrong component would be off by
  // tens of per cent. The half model's F_x (zero for the whole pipe) is
  // mesh noise, 0.24 % of F_y; the quarter model's is zero by its mirror.
  const auto newton = FlowMethod::regularized_newton;
  const auto whole = force(false, false, newton), half = force(true, false, newton),
             quarter = force(true, true, newton);
  for (const auto& F : {half, quarter})
    CHECK(std::abs(F[1] / whole[1] - 1) < 0.02);
  CHECK(std::abs(half[0]) < 0.01 * std::abs(half[1]));
  CHECK(quarter[0] == 0);
  const auto alg2 = FlowMethod::augmented_lagrangian;
  const auto alg2_half = force(true, false, alg2), alg2_quarter = force(true, true, alg2);
  CHECK(std::abs(alg2_quarter[1] / alg2_half[1] - 1) < 0.02);
  CHECK(alg2_quarter[0] == 0);
}

TEST_CASE("Finite pipe: two ranks give the serial result", "[box][mpi]")
{
  // Every rank solves the whole problem alone (MPI_COMM_SELF), then all
  // together (MPI_COMM_WORLD). Direct: within 1e-8; iterative: within the
  // linear tolerance (1e-7, as above). Bi = 10: the Newtonian stage and
  // the continuation in m on the way; ALG2 (direct) to its tolerances.
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  struct Case
  {
    FlowMethod method;
    LinearSolverParameters linear;
  };
  for (const Case& c : {Case{FlowMethod::regularized_newton, {}},
                        Case{FlowMethod::regularized_newton, iterative()},
                        Case{FlowMethod::augmented_lagrangian, {}}})
  {
    const double tolerance = c.linear.method == LinearMethod::direct ? 1e-8 : 1e-7;
    auto force = [&](MPI_Comm comm)
    {
      Flow3DParameters p;
      p.method = c.method;
      p.density = 0;
      p.regularization_parameter = m;
      p.end_walls = EndWalls::no_slip;
      p.linear = c.linear;
      auto flow = make_box_flow(meshing::build_box(comm, small_finite_pipe(10)), p);
      flow->set_uniform_rheology(eta, yield_stress(10));
      flow->set_pipe_velocity({speed, 0});
      REQUIRE(flow->solve().converged);
      return -flow->pipe_force()[0];
    };
    const double serial = force(MPI_COMM_SELF), parallel = force(MPI_COMM_WORLD);
    std::printf("finite pipe on %d ranks, %s, %s, Bi = 10: %.10g N, serial %.10g N, %+.2e\n",
                size, std::string(flow_method_traits(c.method).key).c_str(),
                to_string(c.linear.method).c_str(), parallel, serial, parallel / serial - 1);
    CHECK(std::abs(parallel / serial - 1) < tolerance);
  }
}

TEST_CASE("A failed Krylov solve is retried with the direct solver", "[box][fallback]")
{
  // The one-layer slab stalls FGMRES (every vertex on the boundary: a
  // small inf-sup constant); the flow retries with MUMPS and keeps it.
  LinearSolverParameters linear = iterative();
  linear.max_iterations = 50;
  const Result3D direct = drag_3d(slab(16, 0.004), 0.0, EndWalls::slip);
  const Result3D retried = drag_3d(slab(16, 0.004), 0.0, EndWalls::slip, linear);
  CHECK(retried.stats.converged);
  CHECK(std::abs(retried.drag / direct.drag - 1) < 1e-9);
  // ... and with the rigid lid, whose direct solve needs a pressure datum.
  const Result3D lid_direct = drag_3d(slab(16, 0.004), 0.0, EndWalls::slip, {},
                                      SurfaceCondition::rigid_lid);
  const Result3D lid_retried
      = drag_3d(slab(16, 0.004), 0.0, EndWalls::slip, linear, SurfaceCondition::rigid_lid);
  CHECK(std::abs(lid_retried.drag / lid_direct.drag - 1) < 1e-9);
}

TEST_CASE("Box: bad geometry and motion refused with the key and the allowed range",
          "[box][bad_input]")
{
  auto refused = [](meshing::BoxGeometry g, const std::string& words)
  {
    try
    {
      meshing::validate(g, 5e6);
    }
    catch (const std::invalid_argument& e)
    {
      const std::string what = e.what();
      INFO(what);
      CHECK(what.find(words) != std::string::npos);
      return;
    }
    FAIL("accepted: " << words);
  };
  meshing::BoxGeometry g = finite_pipe(12);
  g.pipe_length = 0.7;
  refused(g, "pipe_length = 0.7 is longer than the box");
  g = finite_pipe(12);
  g.pipe_y = 0.23;
  refused(g, "pipe_y = 0.23 puts the pipe");
  g = finite_pipe(12);
  g.pipe_x = -0.1;
  refused(g, "pipe_x = -0.1");
  g = finite_pipe(12);
  g.pipe_segments = 4;
  refused(g, "pipe_segments = 4 must be in [8, 1000]");
  g = finite_pipe(12);
  g.width = std::nan("");
  refused(g, "width");
  g = finite_pipe(12);
  g.far_size = 1e-5;
  refused(g, "cells, more than the bound");
  g = finite_pipe(12);
  g.half_width = true;
  g.pipe_x = 0.1;
  refused(g, "symmetry = \"vertical\" needs the pipe at mid-width");

  // Motion the symmetry breaks: a lateral velocity with the vertical plane
  // of symmetry.
  g = finite_pipe(12);
  g.half_width = true;
  Flow3DParameters p;
  p.end_walls = EndWalls::no_slip;
  BinghamStokes3D flow(meshing::build_box(MPI_COMM_WORLD, g), p);
  CHECK_THROWS_WITH(flow.set_pipe_velocity({speed, 0}),
                    Catch::Contains("holds only for vertical motion"));
  CHECK_NOTHROW(flow.set_pipe_velocity({0, speed}));
  // A pipe spanning the box between no-slip end walls would be sheared
  // off at its ends.
  Flow3DParameters q;
  q.end_walls = EndWalls::no_slip;
  CHECK_THROWS_WITH(BinghamStokes3D(meshing::build_box(MPI_COMM_WORLD, slab(12, 0.004)), q),
                    Catch::Contains("slip"));
}

/// Exploration (not a test): env N (pipe edges), T (slab thickness), L
/// (layers), BI, LIN (direct|iterative), MG (gamg|hypre), BOX (box length,
/// finite pipe of length PL), HALF (mid-length symmetry), SKIP2D.
TEST_CASE("measure", "[.measure]")
{
  auto env = [](const char* k, const char* d) { return std::getenv(k) ? std::getenv(k) : d; };
  const int n = std::stoi(env("N", "24"));
  const FlowMethod method = std::getenv("ALG2") ? FlowMethod::augmented_lagrangian
                                                 : FlowMethod::regularized_newton;
  if (std::getenv("SMALL"))
  {
    LinearSolverParameters lin;
    lin.method = linear_method(env("LIN", "direct"));
    lin.relative_tolerance = std::stod(env("LRTOL", "1e-10"));
    drag_3d(small_finite_pipe(n), std::stod(env("BI", "10")), EndWalls::no_slip, lin,
            SurfaceCondition::traction_free, method);
    return;
  }
  const double bingham = std::stod(env("BI", "100"));
  const double F2 = std::getenv("SKIP2D") ? 1.0 : drag_2d(n, bingham);
  meshing::BoxGeometry g = slab(n, std::stod(env("T", "0.004")), std::stoi(env("L", "1")));
  EndWalls walls = EndWalls::slip;
  if (std::getenv("BOX"))
  {
    g.length = std::stod(env("BOX", "0.6"));
    g.pipe_length = std::stod(env("PL", "0.3"));
    g.layers = 0;
    g.half_length = std::getenv("HALF") != nullptr;
    walls = EndWalls::no_slip;
  }
  LinearSolverParameters lin;
  lin.method = linear_method(env("LIN", "direct"));
  lin.velocity_multigrid = env("MG", "gamg");
  const Result3D r = drag_3d(g, bingham, walls, lin,
                             std::getenv("LID") ? SurfaceCondition::rigid_lid
                                                : SurfaceCondition::traction_free);
  std::printf("ratio to 2D %+.3e\n", r.per_metre / F2 - 1);
  for (const ForceSlice& s : r.profile)
    std::printf("  slice z %.4f..%.4f: %.6g N/m\n", s.z0, s.z1, -s.force[0] / (s.z1 - s.z0));
}
