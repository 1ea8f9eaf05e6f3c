// liquepipe — the quadrature points where the exact-yield methods keep
// their point-wise fields (ALG2's split strain rate and multiplier, the
// interior point's cone variables): the points of the degree-2 rule in
// every cell (3 on a triangle, 4 on a tetrahedron), and the DG1 fields that
// carry those values into the forms.
#pragma once

#include "common/dolfinx_fwd.h"

#include <array>
#include <memory>
#include <cstdint>
#include <vector>

namespace liquepipe
{

/// @brief The strain points of every local cell (owned, then ghost) of a
/// triangle or tetrahedron mesh: values of compiled expressions there, and
/// the DG1 field that takes given values there (a linear function is fixed
/// by 3 points on a triangle, 4 on a tetrahedron; with the degree-2 rule
/// the forms then integrate the point values exactly).
class StrainPoints
{
public:
  /// @param[in] mesh triangles or tetrahedra (any geometry degree)
  explicit StrainPoints(const dolfinx::mesh::Mesh& mesh);

  /// Values of `e` at the points, [cell][point][component].
  std::vector<double> at_points(const dolfinx::fem::Expression<double>& e) const;
  /// @brief f (DG1, `k` components) with the values `a` ([cell][point][k])
  /// at the points.
  void to_dg1(const std::vector<double>& a, int k, dolfinx::fem::Function<double>& f) const;
  /// Points per cell (3 or 4).
  int points_per_cell() const { return _n; }
  /// Local cells (owned and ghost).
  std::int32_t num_cells() const { return std::int32_t(_cells.size()); }
  /// Owned cells (the first num_owned_cells()).
  std::int32_t num_owned_cells() const { return _num_owned; }
  /// Local cell indices 0 .. num_cells() - 1.
  const std::vector<std::int32_t>& cells() const { return _cells; }
  /// @brief Local cells with a facet tagged `tag` (e.g. the pipe).
  std::vector<std::int32_t> cells_on(const dolfinx::mesh::MeshTags<std::int32_t>& facets,
                                     int tag) const;

private:
  const dolfinx::mesh::Mesh& _mesh;
  std::vector<std::int32_t> _cells;
  std::int32_t _num_owned = 0;
  int _n = 3; ///< points per cell = vertices per cell
  /// Point values -> DG1 vertex values, [vertex][point].
  std::vector<double> _to_vertex;
};

} // namespace liquepipe
