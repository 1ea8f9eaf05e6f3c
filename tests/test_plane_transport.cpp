// liquepipe — the plane re-consolidation's state carried with the sand
// (MovingPlaneConsolidation, issue 21): a smooth strain field (what the sand
// carries, PlaneConsolidation::material_state) in a
// uniform translation of the soil, without diffusion, on a fixed mesh (the
// semi-Lagrangian update: error bound and its convergence) and on a mesh
// that moves with the sand (exact).
#include <pipe/MovingPlaneConsolidation.h>

#include "catch_dolfinx.h"

#include <basix/finite-element.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/fem/utils.h>
#include <dolfinx/la/Vector.h>
#include <dolfinx/mesh/Mesh.h>
#include <dolfinx/mesh/MeshTags.h>
#include <dolfinx/mesh/generation.h>
#include <dolfinx/mesh/utils.h>
#include <xtensor/xtensor.hpp>
#include <xtensor/xview.hpp>

using namespace liquepipe;

namespace
{
constexpr double L = 2.0, H = 1.2;     // soil [m]
constexpr double D = 0.2;              // the travel is 5 D [m]
constexpr double A = 1000, sigma = 0.12; // the bump in sigma'_v [Pa], [m]
constexpr double x0 = 0.5, y0 = 0.6;   // its start [m]

double bump(double x, double y)
{
  return A * std::exp(-((x - x0) * (x - x0) + (y - y0) * (y - y0)) / (2 * sigma * sigma));
}

meshing::Domain rectangle(int nx)
{
  meshing::Domain d;
  const int ny = int(std::lround(nx * H / L));
  d.mesh = std::make_shared<dolfinx::mesh::Mesh>(dolfinx::mesh::create_rectangle(
      MPI_COMM_WORLD, {{{0.0, 0.0}, {L, H}}}, {std::size_t(nx), std::size_t(ny)},
      dolfinx::mesh::CellType::triangle, dolfinx::mesh::GhostMode::none));
  // The drained surface (the only tag the solver needs).
  auto top = dolfinx::mesh::locate_entities_boundary(
      *d.mesh, 1, [](auto&& x) -> xt::xtensor<bool, 1>
      { return xt::abs(xt::row(x, 1) - H) < 1e-10; });
  std::vector<std::int32_t> values(top.size(), meshing::BoundaryTag::free_surface);
  d.facet_tags = std::make_shared<dolfinx::mesh::MeshTags<std::int32_t>>(d.mesh, 1, top, values);
  return d;
}

/// Max |sigma'_v - exact| / A after the soil travelled 5 D at speed U in
/// `steps` steps; the mesh moves with the sand if `moving_mesh`.
double transport_error(int nx, int steps, bool moving_mesh)
{
  meshing::Domain d = rectangle(nx);
  ConsolidationParameters p;
  p.layer_thickness = H;
  // No diffusion: k = 1e-30 m/s (the storage term alone: u_e stays).
  p.permeability_law = PermeabilityLaw::constant;
  p.permeability = 1e-30;
  PlaneSoilParameters open;
  open.closed = false; // (the sand comes in and goes out through the walls)
  MovingPlaneConsolidation c(d, p, H, open, 0.0);
  // The bump, at every owned node.
  {
    const auto space = c.solver().space();
    const std::int32_t n = space->dofmap()->index_map->size_local();
    const std::vector<double> x = space->tabulate_dof_coordinates(false);
    // (a bump in the strain the sand carries, from sigma'_v0 = 0: r_u,0 = 1)
    const double amplitude = CompressionCurve(p).strain(A);
    std::vector<double> strain(n);
    for (std::int32_t i = 0; i < n; ++i)
      strain[i] = amplitude * bump(x[3 * i], x[3 * i + 1]) / A;
    c.solver().set_material_state({strain, strain});
    c.commit();
  }
  // A uniform velocity U = (0.01, 0) m/s (P1 vector field).
  const double U = 0.01, travel = 5 * D, dt = travel / U / steps;
  auto e = basix::create_element(basix::element::family::P, basix::cell::type::triangle, 1,
                                 basix::element::lagrange_variant::equispaced, false);
  auto V = std::make_shared<dolfinx::fem::FunctionSpace>(
      dolfinx::fem::create_functionspace(d.mesh, e, 2));
  dolfinx::fem::Function<double> v(V);
  v.interpolate(
      [U](auto&& x) -> xt::xarray<double>
      {
        xt::xarray<double> values = xt::zeros<double>({std::size_t(2), x.shape(1)});
        xt::row(values, 0) = U;
        return values;
      });
  for (int k = 1; k <= steps; ++k)
  {
    if (moving_mesh)
    {
      std::span<double> g = d.mesh->geometry().x();
      for (std::size_t i = 0; i < g.size(); i += 3)
        g[i] += U * dt;
    }
    c.advance_to(k * dt, &v);
    c.commit();
  }
  // sigma'_v = gamma' d - u_e at the nodes, against the bump moved by 5 D.
  const auto space = c.solver().space();
  const std::int32_t n = space->dofmap()->index_map->size_local();
  const std::vector<double> x = space->tabulate_dof_coordinates(false);
  const std::vector<double> s = c.solver().effective_stress();
  // (The drained surface holds u_e = 0, so sigma'_v = 0 there, where the
  // bump is 3.7e-6 A: compared below it.)
  // The strain Psi(sigma'_v) (what the sand carries) against the bump moved.
  const CompressionCurve curve(p);
  const double amplitude = curve.strain(A);
  double error = 0;
  for (std::int32_t i = 0; i < n; ++i)
    if (x[3 * i + 1] < H - 1e-9)
      error = std::max(error, std::abs(curve.strain(s[i])
                                       - amplitude * bump(x[3 * i] - travel, x[3 * i + 1]) / A));
  MPI_Allreduce(MPI_IN_PLACE, &error, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return error / amplitude;
}
} // namespace

TEST_CASE("a smooth state carried 5 D by a uniform translation, fixed mesh", "[plane_transport]")
{
  // Courant number U dt / h = 0.5 on every mesh (h = L/nx). One linear
  // interpolation per step (first-order semi-Lagrangian) measured 53 %, 49
  // %, 35 % here with sigma = 0.06 m and h = 0.04, 0.02, 0.01 m (order 0.5:
  // far from its asymptotic first order, the numerical diffusion h U (1 -
  // C)/2 spreading the bump over 5 D); BFECC, second order, is what
  // MovingPlaneConsolidation does.
  const int nx[] = {25, 50, 100}; // sigma/h = 1.5, 3, 6
  double errors[3];
  for (int k = 0; k < 3; ++k)
  {
    const double h = L / nx[k];
    const int steps = int(std::lround(5 * D / (0.5 * h)));
    errors[k] = transport_error(nx[k], steps, false);
    std::printf("transport, fixed mesh: h = %.4f m, %d steps: max error %.4e of the amplitude\n",
                h, steps, errors[k]);
  }
  const double order = std::log2(errors[1] / errors[2]);
  std::printf("observed order %.2f (first: %.2f)\n", order, std::log2(errors[0] / errors[1]));
  // Bounds: the finest mesh (sigma/h = 6) within 8 % of the amplitude, and
  // the error falls at least as h^1.3 (second order expected; 13.4 %,
  // 10.5 %, 4.0 % and 1.40 on the finest pair measured).
  CHECK(errors[2] < 0.08);
  CHECK(order > 1.3);
  CHECK(errors[1] < errors[0]);
}

TEST_CASE("a smooth state carried 5 D with a mesh that moves with the sand", "[plane_transport]")
{
  // No slip of the sand past the nodes: the state stays on its nodes exactly.
  const double error = transport_error(25, 50, true);
  std::printf("transport, mesh moving with the sand: max error %.3e of the amplitude\n", error);
  CHECK(error < 1e-10);
}
