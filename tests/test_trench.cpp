// liquepipe — a pipe floating up in a backfilled trench (issue 21, scene 5):
// the soil zones are honoured. The trench's loose backfill starts fully
// liquefied, the native soil around it did not liquefy (r_u,0 = 0) and,
// with its full effective stress in Eq. (4), stays rigid to the solver's
// resolution while the backfill flows around the rising pipe.
#include <pipe/PipeSoilInteraction.h>
#include <pipe/PlaneSoil.h>
#include <scene/RunScene.h>
#include <scene/Scene.h>
#include <consolidation/SoilZones.h>

#include "catch_dolfinx.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/la/Vector.h>

using namespace liquepipe;

namespace
{
const std::string demos = LIQUEPIPE_SOURCE_DIR "/demos/plane_consolidation/";

/// The shipped scene on a coarser mesh, for `end_time` seconds.
io::RunSpec reduced_trench(double end_time)
{
  std::ifstream in(demos + "trench_permeable.toml");
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  auto replace = [&](const std::string& from, const std::string& to)
  {
    const auto at = s.find(from);
    REQUIRE(at != std::string::npos);
    s.replace(at, from.size(), to);
  };
  replace("pipe_segments = 48", "pipe_segments = 32");
  replace("far_size = 0.13", "far_size = 0.15");
  replace("end_time = 30.0", "end_time = " + std::to_string(end_time));
  io::Scene scene = io::Scene::from_string(s, "trench_permeable.toml (reduced)");
  return io::read_run(scene);
}

/// Distance of (x, y) to the outline of `polygon` [m].
double distance_to_outline(const std::vector<std::array<double, 2>>& p, double x, double y)
{
  double d = 1e300;
  for (std::size_t i = 0, j = p.size() - 1; i < p.size(); j = i++)
  {
    const double ex = p[i][0] - p[j][0], ey = p[i][1] - p[j][1];
    const double t = std::clamp(((x - p[j][0]) * ex + (y - p[j][1]) * ey) / (ex * ex + ey * ey),
                                0.0, 1.0);
    d = std::min(d, std::hypot(x - p[j][0] - t * ex, y - p[j][1] - t * ey));
  }
  return d;
}
} // namespace

TEST_CASE("a trench of liquefied backfill in native soil that did not liquefy", "[trench]")
{
  const io::RunSpec spec = reduced_trench(2.0);
  PipeSoilInteraction sim(MPI_COMM_WORLD, spec);
  auto& solver = dynamic_cast<PlaneSoil&>(sim.soil()).consolidation().solver();
  const auto polygon = spec.soil.plane.zones.at(0).polygon;
  const double H = spec.tank.height;
  const double gamma_b = spec.soil.consolidation.buoyant_unit_weight();
  auto V = solver.space();
  const std::int32_t n = V->dofmap()->index_map->size_local();

  // t = 0: u_e = sigma'_v0 = gamma' d in the backfill (r_u,0 = 1), 0 in the
  // native soil (r_u,0 = 0): p' = 0 and gamma' d, tau_y = 0 and A gamma' d.
  {
    const std::vector<double> x = V->tabulate_dof_coordinates(false);
    std::span<const double> u = solver.excess_pore_pressure_function()->x()->array();
    std::span<const double> zone = solver.node_zone()->x()->array();
    double err[2] = {0, 0};
    int count[2] = {0, 0};
    for (std::int32_t i = 0; i < n; ++i)
    {
      const double px = x[3 * i], py = x[3 * i + 1];
      if (distance_to_outline(polygon, px, py) < 1e-9 or py > H - 1e-9)
        continue; // on the outline or the drained surface
      const bool in = inside(polygon, px, py);
      CHECK(zone[i] == (in ? 1.0 : 0.0));
      const double expected = in ? gamma_b * (H - py) : 0.0;
      err[in] = std::max(err[in], std::abs(u[i] - expected) / (gamma_b * H));
      ++count[in];
    }
    MPI_Allreduce(MPI_IN_PLACE, err, 2, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    MPI_Allreduce(MPI_IN_PLACE, count, 2, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    std::printf("t = 0: %d native and %d backfill nodes; |u_e - r_u,0 sigma'_v0| <= %.1e and "
                "%.1e gamma' H\n",
                count[0], count[1], err[0], err[1]);
    CHECK(count[0] > 100);
    CHECK(count[1] > 100);
    CHECK(err[0] < 1e-12);
    CHECK(err[1] < 1e-12);
  }

  // The rising pipe: the backfill flows, the native soil (tau_y ~ 0.69
  // gamma' d, kPa) stays rigid. Measured: the largest speed in the native
  // soil one far-field element (0.15 m) away from the outline against the
  // largest in the backfill.
  while (!sim.finished())
    sim.step();
  sim.prepare_output();
  const auto v = sim.flow().velocity_field();
  std::array<dolfinx::fem::Function<double>, 2> component{dolfinx::fem::Function<double>(V),
                                                          dolfinx::fem::Function<double>(V)};
  for (int c = 0; c < 2; ++c)
    component[c].interpolate(v->sub(c).collapse());
  const std::vector<double> x = V->tabulate_dof_coordinates(false);
  double speed[2] = {0, 0}; // native (away from the outline), backfill
  for (std::int32_t i = 0; i < n; ++i)
  {
    const double px = x[3 * i], py = x[3 * i + 1];
    const double s = std::hypot(component[0].x()->array()[i], component[1].x()->array()[i]);
    if (inside(polygon, px, py))
      speed[1] = std::max(speed[1], s);
    else if (distance_to_outline(polygon, px, py) > 0.15)
      speed[0] = std::max(speed[0], s);
  }
  MPI_Allreduce(MPI_IN_PLACE, speed, 2, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  std::printf("t = %.2f s, w = %.3f mm: largest speed %.3e m/s in the backfill, %.3e m/s in the "
              "native soil (ratio %.2e)\n",
              sim.time(), 1e3 * sim.pipe().displacement()[1], speed[1], speed[0],
              speed[0] / speed[1]);
  CHECK(speed[1] > 1e-4);
  CHECK(speed[0] < 1e-3 * speed[1]);
}

TEST_CASE("Soil zones: overlapping polygons, polygons leaving the domain and degenerate "
          "ones are refused, naming the zone; disjoint ones are accepted",
          "[zones_layout]")
{
  // SoilLayout::validate, which the scenes' zones go through (the trench is
  // one polygon, so a scene cannot make two overlap).
  auto square = [](std::string name, double x0, double y0, double a)
  {
    SoilZone z;
    z.name = std::move(name);
    z.polygon = {{x0, y0}, {x0 + a, y0}, {x0 + a, y0 + a}, {x0, y0 + a}};
    return z;
  };
  const std::array<double, 2> lo = {0.0, 0.0}, hi = {2.0, 1.0};
  auto refused = [&](const SoilLayout& layout, const std::string& name)
  {
    try
    {
      layout.validate(lo, hi);
    }
    catch (const std::invalid_argument& e)
    {
      std::printf("refused: %s\n", e.what());
      return std::string(e.what()).find(name) != std::string::npos;
    }
    return false;
  };
  SoilLayout ok;
  ok.zones = {square("left", 0.1, 0.1, 0.3), square("right", 1.0, 0.1, 0.3)};
  REQUIRE_NOTHROW(ok.validate(lo, hi));
  CHECK(ok.zone_at(0.2, 0.2) == 1);
  CHECK(ok.zone_at(1.1, 0.2) == 2);
  CHECK(ok.zone_at(0.7, 0.2) == 0);

  SoilLayout corner_inside; // a corner of one strictly inside the other
  corner_inside.zones = {square("a", 0.1, 0.1, 0.4), square("b", 0.3, 0.3, 0.4)};
  CHECK(refused(corner_inside, "b"));
  SoilLayout crossing; // a cross: no corner inside the other, the edges cross
  crossing.zones = {square("wide", 0.1, 0.4, 0.2), square("tall", 0.15, 0.3, 0.1)};
  crossing.zones[0].polygon = {{0.1, 0.4}, {0.9, 0.4}, {0.9, 0.5}, {0.1, 0.5}};
  crossing.zones[1].polygon = {{0.45, 0.2}, {0.55, 0.2}, {0.55, 0.8}, {0.45, 0.8}};
  CHECK(refused(crossing, "tall"));
  SoilLayout outside;
  outside.zones = {square("out", 1.8, 0.5, 0.4)};
  CHECK(refused(outside, "out"));
  SoilLayout flat;
  flat.zones = {square("flat", 0.1, 0.1, 0.3)};
  flat.zones[0].polygon = {{0.1, 0.1}, {0.5, 0.1}, {0.9, 0.1}};
  CHECK(refused(flat, "flat"));
}
