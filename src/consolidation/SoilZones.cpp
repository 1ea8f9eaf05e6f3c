#include "consolidation/SoilZones.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace liquepipe
{

bool inside(const std::vector<std::array<double, 2>>& polygon, double x, double y)
{
  bool in = false;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++)
  {
    const auto& a = polygon[i];
    const auto& b = polygon[j];
    if ((a[1] > y) != (b[1] > y)
        and x < (b[0] - a[0]) * (y - a[1]) / (b[1] - a[1]) + a[0])
      in = !in;
  }
  return in;
}

double vertical_length_inside(const std::vector<std::array<double, 2>>& polygon, double x,
                              double y0, double y1)
{
  // Where the line x = const crosses the edges; between consecutive
  // crossings it is alternately outside and inside.
  std::vector<double> ys;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++)
  {
    const auto& a = polygon[j];
    const auto& b = polygon[i];
    if ((a[0] <= x) != (b[0] <= x))
      ys.push_back(a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0]));
  }
  std::sort(ys.begin(), ys.end());
  double length = 0;
  for (std::size_t k = 0; k + 1 < ys.size(); k += 2)
    length += std::max(0.0, std::min(ys[k + 1], y1) - std::max(ys[k], y0));
  return length;
}

int SoilLayout::zone_at(double x, double y) const
{
  for (std::size_t k = 0; k < zones.size(); ++k)
    if (inside(zones[k].polygon, x, y))
      return int(k) + 1;
  return 0;
}

double SoilLayout::overburden(double x, double y, double ys) const
{
  const double gb = base.buoyant_unit_weight();
  double s = gb * (ys - y);
  for (const auto& z : zones)
    s += (z.soil.buoyant_unit_weight() - gb) * vertical_length_inside(z.polygon, x, y, ys);
  return s;
}

namespace
{
double area(const std::vector<std::array<double, 2>>& p)
{
  double a = 0;
  for (std::size_t i = 0, j = p.size() - 1; i < p.size(); j = i++)
    a += p[j][0] * p[i][1] - p[i][0] * p[j][1];
  return 0.5 * a;
}

/// Proper crossing of segments ab and cd (not at shared end points).
bool cross(const std::array<double, 2>& a, const std::array<double, 2>& b,
           const std::array<double, 2>& c, const std::array<double, 2>& d)
{
  auto orient = [](const auto& p, const auto& q, const auto& r)
  { return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]); };
  const double scale = 1e-12 * (std::abs(b[0] - a[0]) + std::abs(b[1] - a[1])
                                + std::abs(d[0] - c[0]) + std::abs(d[1] - c[1]));
  const double o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a),
               o4 = orient(c, d, b);
  return ((o1 > scale and o2 < -scale) or (o1 < -scale and o2 > scale))
         and ((o3 > scale and o4 < -scale) or (o3 < -scale and o4 > scale));
}
} // namespace

void SoilLayout::validate(std::array<double, 2> lo, std::array<double, 2> hi) const
{
  base.validate();
  const double tol = 1e-9 * std::max(hi[0] - lo[0], hi[1] - lo[1]);
  for (std::size_t k = 0; k < zones.size(); ++k)
  {
    const SoilZone& z = zones[k];
    auto fail = [&](const std::string& what)
    { throw std::invalid_argument("soil zone '" + z.name + "': " + what); };
    if (z.polygon.size() < 3)
      fail("a polygon needs at least 3 corners");
    if (std::abs(area(z.polygon)) <= tol * tol)
      fail("the polygon has no area");
    for (auto& c : z.polygon)
      if (c[0] < lo[0] - tol or c[0] > hi[0] + tol or c[1] < lo[1] - tol or c[1] > hi[1] + tol)
        fail(fmt::format("corner ({:g}, {:g}) m lies outside the domain [{:g}, {:g}] x [{:g}, "
                         "{:g}] m",
                         c[0], c[1], lo[0], hi[0], lo[1], hi[1]));
    try
    {
      z.soil.validate();
    }
    catch (const std::exception& e)
    {
      fail(e.what());
    }
    for (std::size_t m = 0; m < k; ++m)
    {
      const SoilZone& o = zones[m];
      bool overlap = false;
      for (auto& c : z.polygon)
        overlap |= inside(o.polygon, c[0], c[1]);
      for (auto& c : o.polygon)
        overlap |= inside(z.polygon, c[0], c[1]);
      for (std::size_t i = 0, j = z.polygon.size() - 1; i < z.polygon.size(); j = i++)
        for (std::size_t p = 0, q = o.polygon.size() - 1; p < o.polygon.size(); q = p++)
          overlap |= cross(z.polygon[j], z.polygon[i], o.polygon[q], o.polygon[p]);
      if (overlap)
        fail("overlaps zone '" + o.name + "'; zones must not overlap");
    }
  }
}

} // namespace liquepipe
