// liquepipe — verification of the plane (2D) re-consolidation: the column
// model recovered in a laterally uniform layer, a 2D analytic solution with
// its convergence order, and the water balance at impervious and drained
// boundaries around a pipe.
#include "reference.h"

#include <consolidation/PlaneConsolidation.h>
#include <consolidation/Reconsolidation1D.h>
#include <meshing/PipeMeshes.h>
#include <scene/ConsolidationScene.h>
#include <scene/Scene.h>

#include "catch_dolfinx.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>
#include <vector>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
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
const std::string demos = LIQUEPIPE_SOURCE_DIR "/demos/consolidation/";

enum Side : int
{
  bottom = 1,
  left = 2,
  right = 3,
  top = 4
};

struct Rectangle
{
  std::shared_ptr<dolfinx::mesh::Mesh> mesh;
  std::shared_ptr<dolfinx::mesh::MeshTags<std::int32_t>> facets;
};

/// [0, w] x [0, H] in nx x ny cells (right-diagonal triangles or
/// quadrilaterals), sides tagged; the
/// rows of nodes at the column model's depths (`depths`, from the top) if
/// given.
Rectangle rectangle(double w, double H, int nx, int ny, const std::vector<double>& depths = {},
                    dolfinx::mesh::CellType cell = dolfinx::mesh::CellType::triangle)
{
  Rectangle r;
  r.mesh = std::make_shared<dolfinx::mesh::Mesh>(dolfinx::mesh::create_rectangle(
      MPI_COMM_WORLD, {{{0.0, 0.0}, {w, H}}}, {std::size_t(nx), std::size_t(ny)}, cell,
      dolfinx::mesh::GhostMode::none));
  if (!depths.empty())
  {
    // Row j of the uniform mesh (y = j H/ny) moves to y = H - depths[ny - j].
    std::span<double> x = r.mesh->geometry().x();
    for (std::size_t i = 0; i < x.size(); i += 3)
    {
      const int j = int(std::lround(x[i + 1] / H * ny));
      x[i + 1] = H - depths[ny - j];
    }
  }
  const double eps = 1e-10 * std::max(w, H);
  std::vector<std::pair<std::int32_t, int>> tagged;
  auto mark = [&](int tag, int axis, double value)
  {
    for (auto f : dolfinx::mesh::locate_entities_boundary(
             *r.mesh, 1, [&](auto&& x) -> xt::xtensor<bool, 1>
             { return xt::abs(xt::row(x, axis) - value) < eps; }))
      tagged.emplace_back(f, tag);
  };
  mark(bottom, 1, 0.0);
  mark(top, 1, H);
  mark(left, 0, 0.0);
  mark(right, 0, w);
  std::sort(tagged.begin(), tagged.end());
  std::vector<std::int32_t> indices;
  std::vector<std::int32_t> values;
  for (auto [f, t] : tagged)
    if (indices.empty() or indices.back() != f)
      indices.push_back(f), values.push_back(t);
  r.facets = std::make_shared<dolfinx::mesh::MeshTags<std::int32_t>>(r.mesh, 1, indices, values);
  return r;
}

/// Owned nodal values of `u` with their coordinates.
struct Nodal
{
  std::vector<double> x, y, u;
};
Nodal nodal(const dolfinx::fem::Function<double>& u)
{
  auto V = u.function_space();
  const std::int32_t n = V->dofmap()->index_map->size_local();
  const std::vector<double> X = V->tabulate_dof_coordinates(false);
  Nodal out;
  for (std::int32_t i = 0; i < n; ++i)
  {
    out.x.push_back(X[3 * i]);
    out.y.push_back(X[3 * i + 1]);
    out.u.push_back(u.x()->array()[i]);
  }
  return out;
}

double max_all(double v)
{
  MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return v;
}
} // namespace

TEST_CASE("Plane consolidation of a laterally uniform layer is the column model "
          "(Table 2 sets 1-3)",
          "[plane_uniform]")
{
  for (const char* file :
       {"horsten2016_sample2.toml", "adamidis2016_oa2eq2.toml", "towhata1999.toml"})
  {
    liquepipe::io::Scene scene = liquepipe::io::Scene::from_file(demos + file);
    ConsolidationParameters p = liquepipe::io::read_consolidation_parameters(scene);
    const double end = liquepipe::io::read_consolidation_output(scene, p).end_time;
    const double H = p.layer_thickness, gH = p.buoyant_unit_weight() * H;
    // The same vertical resolution: the column's node depths as the rows.
    // Quadrilaterals: the plane model's equations are the column's exactly;
    // triangles: another discretisation of the same equations.
    double worst[2] = {0, 0}, U[2] = {0, 0};
    int outputs = 0;
    for (int quads : {1, 0})
    {
      Reconsolidation1D column(MPI_COMM_SELF, p);
      const Rectangle r
          = rectangle(0.1 * H, H, 1, p.cells, column.node_depths(),
                      quads ? dolfinx::mesh::CellType::quadrilateral
                            : dolfinx::mesh::CellType::triangle);
      PlaneConsolidation plane(r.mesh, *r.facets, p, H, {top});
      outputs = 0;
      for (double t = end / 20; t <= end * (1 + 1e-12); t += end / 20, ++outputs)
      {
        column.advance_to(t);
        plane.advance_to(t);
        const Nodal n = nodal(*plane.excess_pore_pressure_function());
        for (std::size_t i = 0; i < n.u.size(); ++i)
          worst[quads] = std::max(worst[quads],
                                  std::abs(n.u[i] - column.excess_pore_pressure(H - n.y[i])));
      }
      worst[quads] = max_all(worst[quads]) / gH;
      U[quads] = plane.degree_of_dissipation() - column.degree_of_dissipation();
    }
    std::printf("%s: plane vs column at %d output times to %g s: max |u_e - u_e,column| = "
                "%.2e gamma'H on quadrilaterals (tol 1e-6), %.2e on triangles (tol 1e-3, "
                "the column's own accuracy here); U differs by %.1e / %.1e\n",
                file, outputs, end, worst[1], worst[0], U[1], U[0]);
    CHECK(worst[1] <= 1e-6);
    CHECK(worst[0] <= 1e-3);
    CHECK(std::abs(U[1]) <= 1e-9);
  }
}

TEST_CASE("A rectangle drained on two adjacent sides: the product of 1D series "
          "solutions, converging with the mesh",
          "[plane_analytic]")
{
  // Constant k and E_oed: linear. Initial u_e = gamma' d (r_u,0 = 1),
  // drained at the top (d = 0) and at x = a, impervious at the base and x = 0:
  // u_e = gamma' H f(d, Tv_H) g(x, Tv_a), both 1D series.
  ConsolidationParameters p;
  p.layer_thickness = 1.0;
  p.permeability_law = PermeabilityLaw::constant;
  p.permeability = 1e-5;
  p.stiffness_law = StiffnessLaw::constant;
  p.oedometer_stiffness = 2e6;
  const double a = 1.0, H = p.layer_thickness;
  const double cv = p.permeability * p.oedometer_stiffness / p.unit_weight_water;
  const double gb = p.buoyant_unit_weight(), gH = gb * H;
  const std::vector<double> Tvs = {0.02, 0.1, 0.3};
  std::vector<double> errors;
  for (int n : {8, 16, 32})
  {
    ConsolidationParameters q = p;
    // Time error below the space error: the tolerance falls with h^2.
    q.time_tolerance = 1e-4 * std::pow(8.0 / n, 2);
    q.initial_step = 1e-4 * H * H / cv;
    q.max_step = 0.01 * H * H / cv;
    const Rectangle r = rectangle(a, H, n, n);
    PlaneConsolidation plane(r.mesh, *r.facets, q, H, {top, right});
    double worst = 0;
    for (double Tv : Tvs)
    {
      plane.advance_to(Tv * H * H / cv);
      const Nodal u = nodal(*plane.excess_pore_pressure_function());
      for (std::size_t i = 0; i < u.u.size(); ++i)
      {
        const double exact = reference::terzaghi_triangular(H - u.y[i], Tv, H, gb)
                             * reference::drained_one_side_uniform(u.x[i], Tv * H * H / (a * a), a);
        worst = std::max(worst, std::abs(u.u[i] - exact));
      }
    }
    errors.push_back(max_all(worst) / gH);
    std::printf("2D analytic, %dx%d cells: max nodal |u_e - exact| at Tv = 0.02, 0.1, 0.3 "
                "= %.3e gamma'H\n",
                n, n, errors.back());
  }
  const double order1 = std::log2(errors[0] / errors[1]), order2 = std::log2(errors[1] / errors[2]);
  std::printf("2D analytic: observed orders %.2f, %.2f in the max norm (P1: 2)\n", order1,
              order2);
  CHECK(errors.back() <= 0.005); // 0.5 % of the largest initial u_e, gamma' H
  CHECK(order2 >= 1.5);
  CHECK(errors[2] < errors[1]);
  CHECK(errors[1] < errors[0]);
}

TEST_CASE("Around a pipe: no water through an impervious pipe, and the water "
          "balance of a drained one",
          "[plane_flux]")
{
  liquepipe::io::Scene scene = liquepipe::io::Scene::from_file(demos + "horsten2016_sample2.toml");
  ConsolidationParameters p = liquepipe::io::read_consolidation_parameters(scene);
  p.newton_tolerance = 1e-12;
  meshing::TankGeometry g;
  g.width = 2.0;
  g.height = p.layer_thickness;
  g.pipe_x = 1.0;
  g.pipe_y = 0.6;
  g.pipe_diameter = 0.2;
  g.pipe_segments = 32;
  g.far_size = 0.1;
  g.order = 1;
  const meshing::Domain d = meshing::build_tank(MPI_COMM_WORLD, g);
  const double gH = p.buoyant_unit_weight() * p.layer_thickness;
  using meshing::BoundaryTag;
  {
    PlaneConsolidation plane(d.mesh, *d.facet_tags, p, g.height, {BoundaryTag::free_surface});
    double worst = 0, surface_min = 1e300;
    for (double t : {1.0, 5.0, 20.0, 40.0})
    {
      plane.advance_to(t);
      const double pipe = plane.boundary_flux(BoundaryTag::pipe);
      const double surface = plane.boundary_flux(BoundaryTag::free_surface);
      worst = std::max(worst, std::abs(pipe) / std::abs(surface));
      surface_min = std::min(surface_min, surface);
    }
    const double balance = std::abs(plane.expelled_water() - plane.volume_change())
                           / plane.volume_change();
    std::printf("impervious pipe: |flux through the pipe| / flux through the surface <= %.2e "
                "(tol 1e-10); water balance %.2e; U = %.3f at 40 s, max u_e %.3g gamma'H\n",
                worst, balance, plane.degree_of_dissipation(),
                plane.max_excess_pore_pressure() / gH);
    CHECK(surface_min > 0);
    CHECK(worst <= 1e-10);
    CHECK(balance <= 1e-8);
  }
  {
    PlaneConsolidation plane(d.mesh, *d.facet_tags, p, g.height,
                             {BoundaryTag::free_surface, BoundaryTag::pipe});
    for (double t : {1.0, 5.0, 20.0})
      plane.advance_to(t);
    const double surface = plane.expelled_water(BoundaryTag::free_surface);
    const double pipe = plane.expelled_water(BoundaryTag::pipe);
    const double balance = std::abs(surface + pipe - plane.volume_change()) / plane.volume_change();
    std::printf("drained pipe: expelled through the surface %.4e, through the pipe %.4e m^2/m; "
                "volume change %.4e: balance %.2e (tol 1e-8)\n",
                surface, pipe, plane.volume_change(), balance);
    CHECK(pipe > 0);
    CHECK(balance <= 1e-8);
    CHECK(plane.min_excess_pore_pressure() >= -1e-9 * gH);
  }
}
