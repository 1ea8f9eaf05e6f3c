// liquepipe — soil zones of the plane (2D) re-consolidation: polygons (a
// backfilled trench, a drain, a partly liquefied zone) with their own soil
// laws and initial pore-pressure ratio, in a base soil.
#pragma once

#include "consolidation/ConsolidationParameters.h"

#include <array>
#include <string>
#include <vector>

namespace liquepipe
{

/// @brief A polygon of soil with its own parameters (SI units).
struct SoilZone
{
  std::string name;
  /// Corners (x, y) [m], in order (either orientation), not self-crossing.
  std::vector<std::array<double, 2>> polygon;
  /// Unit weights, initial void ratio, r_u,0, the laws of Eqs. (13)-(14);
  /// the time stepping and Newton settings are the base soil's.
  ConsolidationParameters soil;
};

/// @brief The base soil and the zones in it. Zone 0 is the base soil
/// (everything outside the polygons), zone k + 1 the polygon `zones[k]`.
struct SoilLayout
{
  ConsolidationParameters base;
  std::vector<SoilZone> zones;

  /// Number of zones with the base soil.
  int size() const { return 1 + int(zones.size()); }
  /// The soil of zone `z` (0: the base).
  const ConsolidationParameters& soil(int z) const { return z == 0 ? base : zones[z - 1].soil; }
  /// @brief The zone holding the point (x, y) (0 if no polygon does).
  int zone_at(double x, double y) const;
  /// @brief The buoyant overburden at (x, y) below the surface y_s:
  /// int_y^{y_s} (gamma_sat - gamma_w) dy' through the zones above the point
  /// [Pa] (the geostatic vertical effective stress, gamma' d in one soil).
  double overburden(double x, double y, double surface_elevation) const;
  /// @brief Check the zones: polygons of >= 3 corners with a positive area,
  /// inside [x0, x1] x [y0, y1], not overlapping one another (corners of one
  /// strictly inside another, or crossing edges); each soil valid.
  /// @throws std::invalid_argument naming the zone
  void validate(std::array<double, 2> lower, std::array<double, 2> upper) const;
};

/// @brief Length of the vertical segment x = const, y in [y0, y1], inside
/// `polygon` [m].
double vertical_length_inside(const std::vector<std::array<double, 2>>& polygon, double x,
                              double y0, double y1);
/// True if (x, y) lies inside `polygon` (even-odd rule).
bool inside(const std::vector<std::array<double, 2>>& polygon, double x, double y);

} // namespace liquepipe
