// liquepipe — the 3D Stokes sphere (issue 38): drag on a sphere translating
// in a fixed concentric sphere against the exact solution.
#include <flow/SphereStokes.h>
#include <meshing/SphereShell.h>

#include "catch_dolfinx.h"
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>
#include <algorithm>

using namespace liquepipe;

namespace
{
constexpr double mu = 2.0;     // [Pa s]
constexpr double speed = 0.01; // [m/s]
constexpr double b = 1.0;      // container radius [m]
constexpr int ci_segments = 24; // the CI mesh

struct Run
{
  double error;       ///< relative error of the reaction drag
  double surface;     ///< relative error of the traction drag
  std::int64_t unknowns;
  double seconds;
  double drag;
  int iterations;
};

/// Mesh the shell a = l b with n edges round the sphere's great circle and
/// the outer size scaled with it, solve, compare with the exact drag.
Run run(double l, int n, double outer_size, const LinearSolverParameters& linear = {})
{
  const auto start = std::chrono::steady_clock::now();
  meshing::SphereShellGeometry g;
  g.inner_radius = l * b;
  g.outer_radius = b;
  g.inner_segments = n;
  g.outer_size = outer_size;
  SphereStokes stokes(meshing::build_sphere_shell(MPI_COMM_WORLD, g), mu, linear);
  const SphereDrag d = stokes.solve(speed);
  const double exact = sphere_shell_drag(mu, speed, g.inner_radius, b);
  const double seconds
      = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  Run r{d.reaction / exact - 1, d.traction / exact - 1, d.unknowns, seconds, d.reaction,
        d.krylov_iterations};
  std::printf("sphere_shell l = %.3g, n = %d, outer_size = %.3g, %s: %lld unknowns, drag %.9g N "
              "(exact %.9g N), error %+.3e (traction %+.3e), %d iterations, %.1f s\n",
              l, n, outer_size, to_string(linear.method).c_str(),
              static_cast<long long>(d.unknowns), d.reaction, exact, r.error, r.surface,
              d.krylov_iterations, seconds);
  return r;
}
} // namespace

TEST_CASE("The exact drag of a sphere in a spherical container", "[sphere_shell]")
{
  // K = (1 - l^5) / (1 - 9/4 l + 5/2 l^3 - 9/4 l^5 + l^6), checked against
  // the Stokes stream function f = A r^4 + B r^2 + C r + D/r solved for the
  // four no-slip conditions (F = 8 pi mu C): 124/17 at l = 1/2.
  const double stokes = 6 * std::numbers::pi * mu * 0.5 * speed;
  CHECK(sphere_shell_drag(mu, speed, 0.5, 1.0) / stokes == Approx(124.0 / 17).epsilon(1e-14));
  CHECK(sphere_shell_drag(mu, speed, 0.25, 1.0) / (stokes / 2)
        == Approx(2.1049382716049383).epsilon(1e-14));
  CHECK(sphere_shell_drag(mu, speed, 1e-4, 1.0) / (stokes * 2e-4)
        == Approx(1 + 2.25e-4).epsilon(1e-7));
}

/// The meshes: n edges round the sphere's great circle, the container's size
/// 3.2/n [m] (h = 2 pi a/n at the sphere for a = 0.5 m, growing in r).
double outer_size(int n) { return 3.2 / n; }

TEST_CASE("Stokes drag on a sphere in a concentric sphere, CI mesh", "[sphere_shell]")
{
  for (double l : {0.5, 0.25})
  {
    const Run r = run(l, ci_segments, outer_size(ci_segments));
    CHECK(std::abs(r.error) < 0.005);
  }
}

TEST_CASE("Stokes sphere: the drag error falls at the element's order",
          "[sphere_shell_refinement]")
{
  // P2/P1 converges at h^2 in the energy norm; the reaction, a functional of
  // the solution, at least as fast (measured 2.8-3.7 between these meshes).
  const std::vector<int> segments = {16, ci_segments, 32};
  for (double l : {0.5, 0.25})
  {
    std::vector<Run> runs;
    for (int n : segments)
      runs.push_back(run(l, n, outer_size(n)));
    for (std::size_t k = 1; k < runs.size(); ++k)
    {
      // h is proportional to 1/n everywhere in the shell.
      const double order = std::log(std::abs(runs[k - 1].error / runs[k].error))
                           / std::log(double(segments[k]) / segments[k - 1]);
      std::printf("sphere_shell l = %.3g, n = %d -> %d: observed order %.2f\n", l,
                  segments[k - 1], segments[k], order);
      CHECK(order > 2.0);
    }
  }
}

/// The iterative solver with its default (GAMG) or BoomerAMG velocity cycle.
LinearSolverParameters iterative(const std::string& multigrid = "gamg")
{
  LinearSolverParameters p;
  p.method = LinearMethod::iterative;
  p.velocity_multigrid = multigrid;
  return p;
}

TEST_CASE("Stokes sphere: the iterative solve equals the direct one", "[sphere_shell_iterative]")
{
  // FGMRES stops at a preconditioned residual 1e-10 of the initial one; the
  // drag, a linear functional, then differs from the direct solve's by
  // about that much (measured: below 1e-9).
  for (const std::string multigrid : {"gamg", "hypre"})
  {
    const Run direct = run(0.5, 16, outer_size(16));
    const Run krylov = run(0.5, 16, outer_size(16), iterative(multigrid));
    CHECK(std::abs(krylov.drag / direct.drag - 1) < 1e-8);
    CHECK(krylov.iterations > 1);
  }
}

TEST_CASE("Stokes sphere: Krylov iterations flat over three refinements",
          "[sphere_shell_iterations]")
{
  const std::vector<int> segments = {12, 16, 24};
  std::vector<int> iterations;
  for (int n : segments)
    iterations.push_back(run(0.5, n, outer_size(n), iterative()).iterations);
  const auto [low, high] = std::minmax_element(iterations.begin(), iterations.end());
  std::printf("sphere_shell iterations over the refinements: %d .. %d\n", *low, *high);
  // Flat: within +-30 % of their mean.
  const double mean = (*low + *high) / 2.0;
  CHECK(*high <= 1.3 * mean);
  CHECK(*low >= 0.7 * mean);
}
