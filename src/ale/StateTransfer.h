// liquepipe — values of finite-element functions of one mesh at points of
// another (dolfinx 0.5.2 cannot interpolate between non-matching meshes):
// the flow state carried across a regenerated mesh as Newton's initial guess.
#pragma once

#include "common/dolfinx_fwd.h"

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <mpi.h>

namespace liquepipe
{

/// @brief Evaluates functions of a source mesh at a fixed set of points,
/// whatever the partitions of the source mesh and of the points.
///
/// Each rank's points are sent to the ranks whose local cells' bounding box
/// may hold them, located there with a bounding-box tree and the GJK test
/// (geometry::compute_colliding_cells), and evaluated with
/// fem::Function::eval; the values come back to the rank that asked. A point
/// no cell holds (on a curved boundary the two meshes approximate the exact
/// circle differently, by O(h^3)) takes the value extrapolated from the
/// closest cell of any rank. Collective on the source mesh's communicator.
class PointEvaluator
{
public:
  /// @param[in] source mesh the functions live on
  /// @param[in] points this rank's points, row-major (n, 3)
  PointEvaluator(const dolfinx::mesh::Mesh& source, std::span<const double> points);

  /// @brief Values of `f` (a function on the source mesh, not a mixed one)
  /// at the points, row-major (n, value_size). Collective.
  std::vector<double> evaluate(const dolfinx::fem::Function<double>& f) const;

  /// @brief Values of several scalar P1 functions of one space at the points,
  /// one vector per function. The first call pulls each point back to its
  /// cell once and keeps the weights of the cell's vertices; a call then
  /// costs a weighted sum and one exchange for all the functions (evaluate()
  /// pulls back at every call, which was the bulk of the semi-Lagrangian
  /// transport: demos/plane_consolidation/README.md). At a point outside every cell
  /// the closest cell's linear extrapolation, as evaluate(); `bounded`: that
  /// extrapolation bounded by the cell's vertex values (no new extrema: sand
  /// coming in through an open boundary). Collective.
  /// @pre every function is scalar P1 (its dofs at the cell's vertices) on
  /// the source mesh; the first's space fixes the vertex weights, the others
  /// may be of another space of degree 1 (DG1: a value per cell and vertex)
  std::vector<std::vector<double>>
  evaluate_vertex_fields(const std::vector<const dolfinx::fem::Function<double>*>& fields,
                         bool bounded = false) const;

  /// Number of this rank's points.
  std::size_t size() const { return _n; }
  /// Points (over all ranks) found in no cell, extrapolated from the closest.
  std::int64_t extrapolated() const { return _extrapolated; }
  /// Largest distance of an extrapolated point to its cell [m].
  double max_distance() const { return _max_distance; }

private:
  std::vector<double> rank_boxes(const dolfinx::mesh::Mesh& source) const;
  std::vector<std::int32_t> send_points(std::span<const double> points,
                                        const std::vector<double>& boxes);
  std::vector<double> locate(const dolfinx::mesh::Mesh& source);
  void choose(const std::vector<double>& distance, const std::vector<std::int32_t>& sent_index);
  /// evaluate()'s fall-back when a pull-back fails: point by point.
  void evaluate_one_by_one(const dolfinx::fem::Function<double>& f,
                           std::span<double> values) const;
  /// The vertex weights and dofs of each received point (once).
  void compute_vertex_weights(const dolfinx::fem::FunctionSpace& V) const;
  /// The received points' values (m, vs) back to the ranks that asked,
  /// each point's chosen answer: (n, vs).
  std::vector<double> return_values(const std::vector<double>& values, int vs) const;

  MPI_Comm _comm;
  std::size_t _n;
  double _pad = 0; ///< of the bounding boxes: 1e-6 of the largest rank's extent
  // Points received from each rank (in rank order) and their cells here.
  std::vector<int> _recv_counts, _recv_offsets, _send_counts, _send_offsets;
  std::vector<double> _recv_points;  // (m, 3)
  std::vector<std::int32_t> _cells;  // per received point
  // For each of this rank's points: position of the chosen answer in the
  // buffer returned by evaluate()'s exchange.
  std::vector<std::int64_t> _choice;
  std::int64_t _extrapolated = 0;
  double _max_distance = 0;
  const dolfinx::mesh::Mesh* _source; // (outlived by the mesh: evaluate_vertex_fields)
  // Per received point: its cell's three vertex dofs and their P1 weights.
  mutable std::vector<std::int32_t> _vertex_dofs;
  mutable std::vector<double> _vertex_weights;
};

/// @brief Set `target` (a collapsed or scalar/vector Lagrange function on
/// another mesh) to `source` at its dof coordinates. Collective.
void transfer(const dolfinx::fem::Function<double>& source,
              dolfinx::fem::Function<double>& target);

} // namespace liquepipe
