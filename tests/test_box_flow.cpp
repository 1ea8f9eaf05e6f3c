// liquepipe — the 3D pipe in a box (issue 38): the plane-strain limit
// against the 2D solver, the symmetry planes, the end effect, the
// iterative solver against the direct one.
#include <flow/BinghamStokes.h>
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

/// The 2D drag per metre on the same section (BinghamStokes, weightless).
double drag_2d(int segments, double bingham)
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
  BinghamStokes flow(meshing::build_tank(MPI_COMM_WORLD, t), p);
  flow.set_uniform_rheology(eta, yield_stress(bingham));
  flow.set_pipe_velocity({speed, 0});
  REQUIRE(flow.solve().converged);
  const double F = -flow.pipe_force().reaction[0];
  std::printf("2D section, %d pipe edges, Bi = %g: %lld unknowns, drag %.6g N/m\n", segments,
              bingham, static_cast<long long>(flow.num_dofs()), F);
  return F;
}

struct Result3D
{
  double drag;      ///< on the whole pipe [N]
  double per_metre; ///< drag / pipe length [N/m]
  std::int64_t unknowns;
  Flow3DStats stats;
  std::vector<ForceSlice> profile;
};

Result3D drag_3d(const meshing::BoxGeometry& g, double bingham, EndWalls walls,
                 const LinearSolverParameters& linear = {})
{
  const auto start = std::chrono::steady_clock::now();
  Flow3DParameters p;
  p.density = 0;
  p.regularization_parameter = m;
  p.end_walls = walls;
  p.linear = linear;
  BinghamStokes3D flow(meshing::build_box(MPI_COMM_WORLD, g), p);
  flow.set_uniform_rheology(eta, yield_stress(bingham));
  flow.set_pipe_velocity({speed, 0});
  Result3D r;
  r.stats = flow.solve();
  r.drag = -flow.pipe_force()[0];
  r.per_metre = r.drag / g.pipe_length;
  r.unknowns = flow.num_dofs();
  r.profile = flow.force_profile(6);
  const double seconds
      = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("3D box %g x %g x %g, pipe %g m%s%s, %d edges, Bi = %g, %s: %lld unknowns, drag "
              "%.6g N = %.6g N/m, %d Newton, %lld Krylov iterations, %.1f s\n",
              g.width, g.height, g.length, g.pipe_length, g.half_length ? ", half length" : "",
              walls == EndWalls::slip ? ", slip ends" : ", no-slip ends", g.pipe_segments,
              bingham, to_string(linear.method).c_str(), static_cast<long long>(r.unknowns),
              r.drag, r.per_metre, r.stats.newton_iterations,
              static_cast<long long>(r.stats.krylov_iterations), seconds);
  return r;
}

/// The plane-strain slab: the section, a pipe spanning `thickness`.
meshing::BoxGeometry slab(int segments, double thickness)
{
  meshing::BoxGeometry g = section(segments);
  g.length = thickness;
  g.pipe_length = thickness;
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
    const Result3D r = drag_3d(slab(24, 0.012), bingham, EndWalls::slip);
    std::printf("plane-strain limit, Bi = %g: 3D/2D - 1 = %+.3e\n", bingham,
                r.per_metre / F2 - 1);
    CHECK(std::abs(r.per_metre / F2 - 1) < 0.005);
  }
}

TEST_CASE("measure", "[.measure]")
{
  const int n = std::stoi(std::getenv("N") ? std::getenv("N") : "24");
  const double t = std::stod(std::getenv("T") ? std::getenv("T") : "0.012");
  const double F2 = drag_2d(n, 100);
  if (std::getenv("THREE"))
  {
    meshing::BoxGeometry g = slab(n, t);
    g.layers = std::getenv("L") ? std::stoi(std::getenv("L")) : 0;
    const Result3D r = drag_3d(g, 100, EndWalls::slip);
    std::printf("ratio %+.3e\n", r.per_metre / F2 - 1);
  }
}
