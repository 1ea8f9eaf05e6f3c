// liquepipe — verification of the pieces lateral dragging is built from:
// velocity tables (prescribed motion), the state transfer between two
// meshes of one domain (serial and MPI), and the prescribed-motion time loop.
#include <ale/StateTransfer.h>
#include <pipe/PipeMotion.h>
#include <flow/BinghamStokes.h>
#include <pipe/PipeSoilInteraction.h>

#include "catch_dolfinx.h"
#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/DofMap.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/fem/utils.h>
#include <dolfinx/la/Vector.h>
#include <dolfinx/mesh/Mesh.h>
#include <basix/finite-element.h>
#include <xtensor/xtensor.hpp>
#include <xtensor/xview.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace liquepipe;

TEST_CASE("Velocity table: values, exact travel, breakpoints, extremes",
          "[dragging][table]")
{
  // rest 4 s -> ramp 0.1 s -> 8 mm/s -> ramp down 0.1 s -> rest
  VelocityHistory h{{0, 4, 4.1, 24, 24.1}, {0, 0, 0.008, 0.008, 0}};
  REQUIRE_NOTHROW(h.validate());
  CHECK(h.at(2) == 0);
  CHECK(h.at(4.05) == Approx(0.004).epsilon(1e-12));
  CHECK(h.at(30) == 0);
  // ramp 0.1 s at mean 4 mm/s + 19.9 s at 8 mm/s + ramp down
  const double total = 0.1 * 0.004 + 19.9 * 0.008 + 0.1 * 0.004;
  CHECK(h.travel(0, 30) == Approx(total).epsilon(1e-12));
  CHECK(h.travel(4.0, 4.05) == Approx(0.5 * 0.05 * 0.004).epsilon(1e-12));
  CHECK(h.travel(10, 3) == Approx(-h.travel(3, 10)).epsilon(1e-12));
  CHECK(h.next_breakpoint(4.0) == 4.1);
  CHECK(std::isinf(h.next_breakpoint(24.1)));
  CHECK(h.max_speed() == 0.008);
  auto r = h.travel_range(30);
  CHECK(r[0] == 0);
  CHECK(r[1] == Approx(total).epsilon(1e-12));
  // Back and forth: the extreme is where v changes sign, not at the end.
  VelocityHistory b{{0, 1, 3}, {0.01, 0.01, -0.01}};
  r = b.travel_range(3);
  CHECK(r[1] == Approx(0.01 + 0.005).epsilon(1e-12)); // v = 0 at t = 2
  CHECK(b.travel(0, 3) == Approx(0.01).epsilon(1e-12));
  // Rejected tables.
  CHECK_THROWS(VelocityHistory{{0, 4, 4}, {0, 0, 1}}.validate());
  CHECK_THROWS(VelocityHistory{{1, 4}, {0, 0}}.validate());
  CHECK_THROWS(VelocityHistory{{0, 4}, {0}}.validate());
}

namespace
{
meshing::TankGeometry towhata_tank(double x, int segments, double far)
{
  meshing::TankGeometry g;
  g.width = 0.8;
  g.height = 0.4;
  g.pipe_diameter = 0.03;
  g.pipe_x = x;
  g.pipe_y = 0.1;
  g.pipe_segments = segments;
  g.far_size = far;
  g.grading_distance = 0.1;
  return g;
}
} // namespace

TEST_CASE("State transfer: a quadratic field carried to another mesh of the "
          "same domain is reproduced; serial = MPI",
          "[dragging][transfer]")
{
  // Two different meshes of one tank with the pipe at the same place.
  auto a = meshing::build_tank(MPI_COMM_WORLD, towhata_tank(0.4, 24, 0.06));
  auto b = meshing::build_tank(MPI_COMM_WORLD, towhata_tank(0.4, 40, 0.04));
  auto element = basix::create_element(basix::element::family::P,
                                       basix::cell::type::triangle, 2,
                                       basix::element::lagrange_variant::gll_warped,
                                       false);
  auto Va = std::make_shared<dolfinx::fem::FunctionSpace>(
      dolfinx::fem::create_functionspace(a.mesh, element, 2));
  auto Vb = std::make_shared<dolfinx::fem::FunctionSpace>(
      dolfinx::fem::create_functionspace(b.mesh, element, 2));
  auto field = [](auto&& x) -> xt::xarray<double>
  {
    xt::xarray<double> v = xt::zeros<double>({std::size_t(2), x.shape(1)});
    auto X = xt::row(x, 0), Y = xt::row(x, 1);
    xt::row(v, 0) = 1 + 2 * X + 3 * Y * Y;
    xt::row(v, 1) = X * Y - 0.5 * X * X;
    return v;
  };
  dolfinx::fem::Function<double> fa(Va), fb(Vb), exact(Vb);
  fa.interpolate(field);
  exact.interpolate(field);
  transfer(fa, fb);
  // Away from the pipe the cells are straight and P2 holds a quadratic
  // exactly; on the curved cells the two meshes' maps differ, so the
  // quadratic in x is not exactly a P2 field there: allow O(h^3) there.
  double worst = 0;
  auto xb = Vb->tabulate_dof_coordinates(false);
  std::span<const double> vb = fb.x()->array(), ve = exact.x()->array();
  double worst_far = 0;
  for (std::size_t i = 0; i < vb.size(); ++i)
  {
    const double dx = xb[3 * (i / 2)] - 0.4, dy = xb[3 * (i / 2) + 1] - 0.1;
    const double e = std::abs(vb[i] - ve[i]);
    worst = std::max(worst, e);
    if (std::hypot(dx, dy) > 0.03)
      worst_far = std::max(worst_far, e);
  }
  MPI_Allreduce(MPI_IN_PLACE, &worst, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  MPI_Allreduce(MPI_IN_PLACE, &worst_far, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  int ranks;
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  std::printf("transfer (%d rank(s)): max error %.3e near the pipe, %.3e at "
              "straight cells (field values O(1); tolerances 1e-5, 1e-11)\n",
              ranks, worst, worst_far);
  CHECK(worst_far < 1e-11);
  CHECK(worst < 1e-5);
}

TEST_CASE("State transfer: cached vertex weights give Function::eval's values "
          "of P1 fields on curved cells, inside and outside the mesh; serial = MPI",
          "[dragging][transfer]")
{
  // The semi-Lagrangian transport of the plane re-consolidation evaluates
  // P1 fields at departure points through weights cached per point
  // (PointEvaluator::evaluate_vertex_fields); they must agree with the
  // pull-back at every call (evaluate) to round-off, also for points
  // extrapolated from the nearest cell (outside the tank, inside the pipe).
  auto a = meshing::build_tank(MPI_COMM_WORLD, towhata_tank(0.4, 24, 0.06));
  auto element = basix::create_element(basix::element::family::P,
                                       basix::cell::type::triangle, 1,
                                       basix::element::lagrange_variant::gll_warped,
                                       false);
  auto V = std::make_shared<dolfinx::fem::FunctionSpace>(
      dolfinx::fem::create_functionspace(a.mesh, element, 1));
  dolfinx::fem::Function<double> f(V), g(V);
  f.interpolate([](auto&& x) -> xt::xarray<double>
                { return xt::sin(7 * xt::row(x, 0)) * xt::exp(3 * xt::row(x, 1)); });
  g.interpolate([](auto&& x) -> xt::xarray<double>
                { return 1 + xt::row(x, 0) * xt::row(x, 1); });
  // Points on this rank: the dof coordinates shifted by up to 9 mm (a
  // departure point: many land in other cells, other ranks' cells, the
  // pipe, outside the tank).
  std::vector<double> points = V->tabulate_dof_coordinates(false);
  points.resize(3 * V->dofmap()->index_map->size_local());
  for (std::size_t i = 0; i < points.size() / 3; ++i)
  {
    points[3 * i] += 0.009 * std::sin(1.7 * double(i));
    points[3 * i + 1] += 0.009 * std::cos(2.3 * double(i));
  }
  PointEvaluator at(*a.mesh, points);
  const std::vector<double> ef = at.evaluate(f), eg = at.evaluate(g);
  const auto both = at.evaluate_vertex_fields({&f, &g});
  const auto again = at.evaluate_vertex_fields({&g}); // (the weights kept)
  double worst = 0;
  for (std::size_t i = 0; i < ef.size(); ++i)
    worst = std::max({worst, std::abs(both[0][i] - ef[i]), std::abs(both[1][i] - eg[i]),
                      std::abs(again[0][i] - eg[i])});
  MPI_Allreduce(MPI_IN_PLACE, &worst, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  std::printf("vertex weights against Function::eval: max difference %.3e over %zu points "
              "(%lld extrapolated; values O(1..3); tolerance 1e-12)\n",
              worst, ef.size(), (long long)at.extrapolated());
  CHECK(at.extrapolated() > 0);
  CHECK(worst < 1e-12);
}

TEST_CASE("Rigid lid: hydrostatics give Archimedes' buoyancy, the exact rest "
          "state is a solution, and no fluid crosses the surface",
          "[dragging][rigid_lid]")
{
  auto domain = meshing::build_tank(MPI_COMM_WORLD, towhata_tank(0.4, 24, 0.06));
  FlowParameters p;
  p.density = 1804.3;
  p.surface = SurfaceCondition::rigid_lid;
  p.newton.regularization_parameter = 3000;
  BinghamStokes flow(domain, p);
  flow.set_uniform_rheology(300, 100);
  const double archimedes = p.density * 9.81 * M_PI * 0.03 * 0.03 / 4;
  // The hydrostatic rest state set directly is within O(h^3) of the discrete
  // solution (P1 pressure on curved cells): Newton from it converges in a
  // few iterations, to Archimedes' buoyancy. (flow.hydrostatics: 2.3e-7 on
  // a 128-edge pipe; this pipe has 24 edges and a yield stress.)
  flow.set_pipe_velocity({0, 0});
  flow.set_rest_state(0.4);
  const double F_rest = flow.pipe_force().reaction[1];
  FlowSolveStats st = flow.solve();
  const double F_solved = flow.pipe_force().reaction[1];
  std::printf("rigid lid: buoyancy from the rest state as set %.9g N/m, after a "
              "solve %.9g N/m (%d Newton iteration(s)), Archimedes %.9g N/m: "
              "relative differences %.2e, %.2e (tolerances 1e-2, 1e-4)\n",
              F_rest, F_solved, st.newton_iterations, archimedes,
              F_rest / archimedes - 1, F_solved / archimedes - 1);
  CHECK(st.converged);
  CHECK(st.newton_iterations <= 4);
  CHECK(std::abs(F_rest / archimedes - 1) < 1e-2);
  CHECK(std::abs(F_solved / archimedes - 1) < 1e-4);
  // Dragged: u_y = 0 on the surface, and the force is finite and resists.
  flow.set_pipe_velocity({0.008, 0});
  REQUIRE(flow.solve().converged);
  const PipeForce F = flow.pipe_force();
  auto fields = flow.output_fields();
  const auto& u = *fields[0];
  auto x = u.function_space()->tabulate_dof_coordinates(false);
  double worst = 0, largest = 0;
  std::span<const double> uv = u.x()->array();
  for (std::size_t n = 0; n < x.size() / 3; ++n)
  {
    largest = std::max(largest, std::abs(uv[2 * n]));
    if (std::abs(x[3 * n + 1] - 0.4) < 1e-12)
      worst = std::max(worst, std::abs(uv[2 * n + 1]));
  }
  MPI_Allreduce(MPI_IN_PLACE, &worst, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  MPI_Allreduce(MPI_IN_PLACE, &largest, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  std::printf("rigid lid, dragged at 8 mm/s: F_x = %.6g N/m, max |u_y| on the "
              "surface %.1e m/s (max |u_x| %.3g m/s)\n",
              F.reaction[0], worst, largest);
  CHECK(worst == 0);
  CHECK(F.reaction[0] < 0);
}
