#include "ale/StateTransfer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/CoordinateElement.h>
#include <dolfinx/fem/DofMap.h>
#include <dolfinx/fem/FiniteElement.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/geometry/BoundingBoxTree.h>
#include <dolfinx/geometry/utils.h>
#include <dolfinx/la/Vector.h>
#include <dolfinx/mesh/Geometry.h>
#include <dolfinx/mesh/Mesh.h>

namespace liquepipe
{

PointEvaluator::PointEvaluator(const dolfinx::mesh::Mesh& source,
                               std::span<const double> points)
    : _comm(source.comm()), _n(points.size() / 3), _source(&source)
{
  const std::vector<double> boxes = rank_boxes(source);
  const std::vector<std::int32_t> sent_index = send_points(points, boxes);
  const std::vector<double> distance = locate(source);
  choose(distance, sent_index);
}

/// Bounding boxes of every rank's part of the source mesh (every geometry
/// node, so curved cells are covered): (x0, y0, x1, y1) per rank.
std::vector<double> PointEvaluator::rank_boxes(const dolfinx::mesh::Mesh& source) const
{
  int size;
  MPI_Comm_size(_comm, &size);
  const int tdim = source.topology().dim();
  const std::int32_t num_cells = source.topology().index_map(tdim)->size_local();
  // Bounding box of this rank's part of the source mesh (every geometry
  // node, so curved cells are covered), padded so that points on a shared
  // boundary reach both sides.
  std::array<double, 4> box = {std::numeric_limits<double>::max(),
                               std::numeric_limits<double>::max(),
                               -std::numeric_limits<double>::max(),
                               -std::numeric_limits<double>::max()};
  {
    std::span<const double> x = source.geometry().x();
    const auto& dofs = source.geometry().dofmap();
    for (std::int32_t c = 0; c < num_cells; ++c)
      for (auto n : dofs.links(c))
        for (int j = 0; j < 2; ++j)
        {
          box[j] = std::min(box[j], x[3 * n + j]);
          box[2 + j] = std::max(box[2 + j], x[3 * n + j]);
        }
  }
  std::vector<double> boxes(4 * size);
  MPI_Allgather(box.data(), 4, MPI_DOUBLE, boxes.data(), 4, MPI_DOUBLE, _comm);
  return boxes;
}

/// Each point to every rank whose box (padded, so that points on a shared
/// boundary reach both sides) holds it, or to all ranks if none does;
/// returns, per sent point, its index here.
std::vector<std::int32_t> PointEvaluator::send_points(std::span<const double> points,
                                                      const std::vector<double>& boxes)
{
  int size;
  MPI_Comm_size(_comm, &size);
  double extent = 0;
  for (int r = 0; r < size; ++r)
    if (boxes[4 * r + 2] >= boxes[4 * r])
      extent = std::max({extent, boxes[4 * r + 2] - boxes[4 * r],
                         boxes[4 * r + 3] - boxes[4 * r + 1]});
  const double pad = _pad = 1e-6 * extent;

  // Candidate ranks of each point (all ranks if no box holds it).
  std::vector<std::vector<std::int32_t>> to(size);
  for (std::size_t i = 0; i < _n; ++i)
  {
    bool any = false;
    for (int r = 0; r < size; ++r)
    {
      const double* b = &boxes[4 * r];
      if (points[3 * i] >= b[0] - pad and points[3 * i] <= b[2] + pad
          and points[3 * i + 1] >= b[1] - pad and points[3 * i + 1] <= b[3] + pad)
      {
        to[r].push_back(i);
        any = true;
      }
    }
    if (!any)
      for (int r = 0; r < size; ++r)
        to[r].push_back(i);
  }
  _send_counts.resize(size);
  _send_offsets.assign(size + 1, 0);
  for (int r = 0; r < size; ++r)
  {
    _send_counts[r] = to[r].size();
    _send_offsets[r + 1] = _send_offsets[r] + _send_counts[r];
  }
  std::vector<double> send_points(3 * _send_offsets[size]);
  std::vector<std::int32_t> sent_index(_send_offsets[size]); // my point index
  for (int r = 0; r < size; ++r)
    for (std::size_t j = 0; j < to[r].size(); ++j)
    {
      const std::int64_t k = _send_offsets[r] + j;
      sent_index[k] = to[r][j];
      std::copy_n(points.data() + 3 * to[r][j], 3, send_points.data() + 3 * k);
    }
  _recv_counts.resize(size);
  MPI_Alltoall(_send_counts.data(), 1, MPI_INT, _recv_counts.data(), 1, MPI_INT,
               _comm);
  _recv_offsets.assign(size + 1, 0);
  for (int r = 0; r < size; ++r)
    _recv_offsets[r + 1] = _recv_offsets[r] + _recv_counts[r];
  {
    std::vector<int> sc(size), so(size), rc(size), ro(size);
    for (int r = 0; r < size; ++r)
    {
      sc[r] = 3 * _send_counts[r], so[r] = 3 * _send_offsets[r];
      rc[r] = 3 * _recv_counts[r], ro[r] = 3 * _recv_offsets[r];
    }
    _recv_points.resize(3 * _recv_offsets[size]);
    MPI_Alltoallv(send_points.data(), sc.data(), so.data(), MPI_DOUBLE,
                  _recv_points.data(), rc.data(), ro.data(), MPI_DOUBLE, _comm);
  }
  return sent_index;
}

/// The received points in this rank's cells; the closest cell (and its
/// distance) for those no cell holds. Returns the distances (0: inside).
std::vector<double> PointEvaluator::locate(const dolfinx::mesh::Mesh& source)
{
  int size;
  MPI_Comm_size(_comm, &size);
  const int tdim = source.topology().dim();
  const std::int32_t num_cells = source.topology().index_map(tdim)->size_local();
  const std::size_t m = _recv_offsets[size];
  _cells.assign(m, -1);
  std::vector<double> distance(m, std::numeric_limits<double>::infinity());
  if (num_cells > 0 and m > 0)
  {
    std::vector<std::int32_t> cells(num_cells);
    std::iota(cells.begin(), cells.end(), 0);
    dolfinx::geometry::BoundingBoxTree tree(source, tdim, cells, _pad);
    auto candidates = dolfinx::geometry::compute_collisions(tree, _recv_points);
    auto colliding = dolfinx::geometry::compute_colliding_cells(
        source, candidates, _recv_points);
    std::vector<std::int32_t> lost;
    for (std::size_t p = 0; p < m; ++p)
    {
      auto c = colliding.links(p);
      if (!c.empty())
      {
        _cells[p] = c[0];
        distance[p] = 0;
      }
      else
        lost.push_back(p);
    }
    if (!lost.empty())
    {
      std::vector<double> lost_points(3 * lost.size());
      for (std::size_t k = 0; k < lost.size(); ++k)
        std::copy_n(_recv_points.data() + 3 * lost[k], 3, lost_points.data() + 3 * k);
      auto midpoints = dolfinx::geometry::create_midpoint_tree(source, tdim, cells);
      auto closest = dolfinx::geometry::compute_closest_entity(tree, midpoints,
                                                               source, lost_points);
      auto d2 = dolfinx::geometry::squared_distance(source, tdim, closest,
                                                    lost_points);
      for (std::size_t k = 0; k < lost.size(); ++k)
        if (closest[k] >= 0)
        {
          _cells[lost[k]] = closest[k];
          distance[lost[k]] = std::sqrt(d2[k]);
        }
    }
  }
  return distance;
}

/// The nearest cell's answer for each point (exact hits first), ties to the
/// lowest rank; counted and thrown on every rank.
void PointEvaluator::choose(const std::vector<double>& distance,
                            const std::vector<std::int32_t>& sent_index)
{
  int size;
  MPI_Comm_size(_comm, &size);
  // Distances back to the asking ranks; each point takes the answer of the
  // nearest cell (exact hits first), ties to the lowest rank.
  std::vector<double> answer(_send_offsets[size]);
  MPI_Alltoallv(distance.data(), _recv_counts.data(), _recv_offsets.data(),
                MPI_DOUBLE, answer.data(), _send_counts.data(),
                _send_offsets.data(), MPI_DOUBLE, _comm);
  _choice.assign(_n, -1);
  std::vector<double> best(_n, std::numeric_limits<double>::infinity());
  for (std::size_t k = 0; k < answer.size(); ++k)
  {
    const std::int32_t i = sent_index[k];
    if (answer[k] < best[i])
      best[i] = answer[k], _choice[i] = k;
  }
  // Counted on every rank and thrown on every rank: a throw on one rank
  // only would leave the others waiting in the next collective.
  std::int64_t counts[2] = {0, 0}; // extrapolated, lost
  double max_distance = 0;
  for (std::size_t i = 0; i < _n; ++i)
  {
    if (_choice[i] < 0)
      ++counts[1];
    else if (best[i] > 0)
    {
      ++counts[0];
      max_distance = std::max(max_distance, best[i]);
    }
  }
  std::int64_t total[2];
  MPI_Allreduce(counts, total, 2, MPI_INT64_T, MPI_SUM, _comm);
  MPI_Allreduce(&max_distance, &_max_distance, 1, MPI_DOUBLE, MPI_MAX, _comm);
  _extrapolated = total[0];
  if (total[1] > 0)
    throw std::runtime_error("state transfer: " + std::to_string(total[1])
                             + " point(s) lie in no cell of any rank (empty "
                               "source mesh?)");
}

void PointEvaluator::evaluate_one_by_one(const dolfinx::fem::Function<double>& f,
                                        std::span<double> values) const
{
  const auto& geometry = f.function_space()->mesh()->geometry();
  std::span<const double> x = geometry.x();
  const std::size_t vs = f.function_space()->element()->value_size();
  for (std::size_t p = 0; p < _cells.size(); ++p)
  {
    std::span<const double> point(_recv_points.data() + 3 * p, 3);
    const std::int32_t cell[1] = {_cells[p]};
    std::span<double> value(values.data() + vs * p, vs);
    try
    {
      f.eval(point, {1, 3}, cell, value, {1, vs});
    }
    catch (const std::exception&)
    {
      // The cell's node nearest to the point (its pull-back is exact).
      auto nodes = geometry.dofmap().links(_cells[p]);
      std::int32_t nearest = nodes[0];
      double best = std::numeric_limits<double>::infinity();
      for (auto n : nodes)
      {
        const double d = std::hypot(x[3 * n] - point[0], x[3 * n + 1] - point[1]);
        if (d < best)
          best = d, nearest = n;
      }
      f.eval(std::span<const double>(x.data() + 3 * nearest, 3), {1, 3}, cell, value,
             {1, vs});
    }
  }
}

std::vector<double>
PointEvaluator::evaluate(const dolfinx::fem::Function<double>& f) const
{
  const int vs = f.function_space()->element()->value_size();
  const std::size_t m = _cells.size();
  std::vector<double> values(m * vs, 0.0);
  // eval can throw: the pull-back of a point far outside a curved cell
  // (one that no cell of this rank holds, sent here because it lies in this
  // rank's bounding box) need not converge. Then the points are evaluated
  // one by one, and a point whose pull-back fails takes the value at the
  // cell's node nearest to it: such a point is almost always held by
  // another rank's cell, whose exact answer wins the choice below. Any
  // other failure is agreed on before the exchange.
  std::string error;
  try
  {
    if (m > 0)
      f.eval(_recv_points, {m, 3}, _cells, values, {m, std::size_t(vs)});
  }
  catch (const std::exception&)
  {
    try
    {
      evaluate_one_by_one(f, values);
    }
    catch (const std::exception& e)
    {
      error = e.what();
    }
  }
  int failed = !error.empty(), any = 0;
  MPI_Allreduce(&failed, &any, 1, MPI_INT, MPI_MAX, _comm);
  if (any)
    throw std::runtime_error("state transfer: evaluating the old solution "
                             "failed on a rank"
                             + (error.empty() ? std::string() : ": " + error));
  return return_values(values, vs);
}

std::vector<double> PointEvaluator::return_values(const std::vector<double>& values,
                                                  int vs) const
{
  int size;
  MPI_Comm_size(_comm, &size);
  std::vector<int> sc(size), so(size), rc(size), ro(size);
  for (int r = 0; r < size; ++r)
  {
    sc[r] = vs * _recv_counts[r], so[r] = vs * _recv_offsets[r];
    rc[r] = vs * _send_counts[r], ro[r] = vs * _send_offsets[r];
  }
  std::vector<double> returned(vs * _send_offsets[size]);
  MPI_Alltoallv(values.data(), sc.data(), so.data(), MPI_DOUBLE, returned.data(),
                rc.data(), ro.data(), MPI_DOUBLE, _comm);
  std::vector<double> out(_n * vs);
  for (std::size_t i = 0; i < _n; ++i)
    std::copy_n(returned.data() + vs * _choice[i], vs, out.data() + vs * i);
  return out;
}

void PointEvaluator::compute_vertex_weights(const dolfinx::fem::FunctionSpace& V) const
{
  namespace stdex = std::experimental;
  using mdspan2 = stdex::mdspan<double, stdex::dextents<std::size_t, 2>>;
  using cmdspan2 = stdex::mdspan<const double, stdex::dextents<std::size_t, 2>>;
  const auto& geometry = _source->geometry();
  const auto& cmap = geometry.cmap();
  const auto& x_dofmap = geometry.dofmap();
  std::span<const double> x_g = geometry.x();
  const std::size_t m = _cells.size();
  _vertex_dofs.assign(3 * m, 0);
  _vertex_weights.assign(3 * m, 0.0);
  // Reference coordinates of a 6-node triangle's nodes (basix order:
  // vertices, then the midpoints of edges (1, 2), (0, 2), (0, 1)).
  constexpr double nodes_ref[6][2] = {{0, 0}, {1, 0}, {0, 1}, {0.5, 0.5}, {0, 0.5}, {0.5, 0}};
  std::vector<double> cell_x;
  for (std::size_t p = 0; p < m; ++p)
  {
    const std::int32_t c = _cells[p];
    if (c < 0)
      continue; // never chosen (no cell here)
    auto x_dofs = x_dofmap.links(c);
    const std::size_t nd = x_dofs.size();
    cell_x.resize(2 * nd);
    for (std::size_t i = 0; i < nd; ++i)
      for (int j = 0; j < 2; ++j)
        cell_x[2 * i + j] = x_g[3 * x_dofs[i] + j];
    std::array<double, 2> X = {0, 0};
    try
    {
      cmap.pull_back_nonaffine(mdspan2(X.data(), 1, 2), cmdspan2(_recv_points.data() + 3 * p, 1, 2),
                               cmdspan2(cell_x.data(), nd, 2));
    }
    catch (const std::exception&)
    {
      // As evaluate(): the value at the cell's node nearest to the point.
      std::size_t nearest = 0;
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < std::min<std::size_t>(nd, 6); ++i)
      {
        const double d = std::hypot(cell_x[2 * i] - _recv_points[3 * p],
                                    cell_x[2 * i + 1] - _recv_points[3 * p + 1]);
        if (d < best)
          best = d, nearest = i;
      }
      X = {nodes_ref[nearest][0], nodes_ref[nearest][1]};
    }
    // The P1 basis on the reference triangle (extrapolates linearly for a
    // point outside its cell, as Function::eval does; evaluate_vertex_fields
    // bounds such values by the cell's).
    const double w[3] = {1.0 - X[0] - X[1], X[0], X[1]};
    auto dofs = V.dofmap()->cell_dofs(c);
    for (int i = 0; i < 3; ++i)
      _vertex_dofs[3 * p + i] = dofs[i], _vertex_weights[3 * p + i] = w[i];
  }
}

namespace
{
/// The P1 value with vertex weights w and vertex values v; `bounded`, where a
/// weight is negative (a point outside its cell: no cell holds it), the
/// linear extrapolation bounded by the vertex values: a curved boundary's sliver
/// (O(h^3) wide) changes nothing, and sand coming in through an open
/// boundary takes the boundary's values instead of making new extrema (a
/// strain of the wrong sign, growing step by step at an inflow).
double weighted(const double* w, std::array<double, 3> v, bool bounded)
{
  const double value = w[0] * v[0] + w[1] * v[1] + w[2] * v[2];
  if (!bounded or (w[0] >= 0 and w[1] >= 0 and w[2] >= 0))
    return value;
  return std::clamp(value, std::min({v[0], v[1], v[2]}), std::max({v[0], v[1], v[2]}));
}
} // namespace

std::vector<std::vector<double>> PointEvaluator::evaluate_vertex_fields(
    const std::vector<const dolfinx::fem::Function<double>*>& fields, bool bounded) const
{
  if (fields.empty())
    return {};
  const auto& V = *fields.front()->function_space();
  if (V.element()->space_dimension() != 3 or V.element()->value_size() != 1
      or V.mesh().get() != _source)
    throw std::invalid_argument("PointEvaluator::evaluate_vertex_fields: not scalar P1 "
                                "triangles on the source mesh");
  if (_vertex_weights.size() != 3 * _cells.size())
    compute_vertex_weights(V);
  const std::size_t m = _cells.size(), k = fields.size();
  std::vector<double> values(m * k, 0.0);
  for (std::size_t j = 0; j < k; ++j)
  {
    const auto& W = *fields[j]->function_space();
    std::span<const double> a = fields[j]->x()->array();
    if (W.dofmap() == V.dofmap())
    {
      for (std::size_t p = 0; p < m; ++p)
        values[k * p + j] = weighted(&_vertex_weights[3 * p],
                                     {a[_vertex_dofs[3 * p]], a[_vertex_dofs[3 * p + 1]],
                                      a[_vertex_dofs[3 * p + 2]]},
                                     bounded);
      continue;
    }
    // Another space of degree 1 (a DG1 field: one value per cell and
    // vertex): the same weights, its own dofs (the same vertex order).
    if (W.element()->space_dimension() != 3 or W.element()->value_size() != 1
        or W.mesh().get() != _source)
      throw std::invalid_argument("PointEvaluator::evaluate_vertex_fields: not a scalar field "
                                  "of degree 1 on the source mesh");
    for (std::size_t p = 0; p < m; ++p)
    {
      if (_cells[p] < 0)
        continue;
      auto dofs = W.dofmap()->cell_dofs(_cells[p]);
      values[k * p + j]
          = weighted(&_vertex_weights[3 * p], {a[dofs[0]], a[dofs[1]], a[dofs[2]]}, bounded);
    }
  }
  const std::vector<double> out = return_values(values, int(k));
  std::vector<std::vector<double>> split(k, std::vector<double>(_n));
  for (std::size_t i = 0; i < _n; ++i)
    for (std::size_t j = 0; j < k; ++j)
      split[j][i] = out[k * i + j];
  return split;
}

void transfer(const dolfinx::fem::Function<double>& source,
              dolfinx::fem::Function<double>& target)
{
  auto V = target.function_space();
  const std::vector<double> x = V->tabulate_dof_coordinates(false);
  PointEvaluator evaluator(*source.function_space()->mesh(), x);
  const std::vector<double> values = evaluator.evaluate(source);
  const int bs = V->dofmap()->bs();
  if (source.function_space()->element()->value_size() != bs)
    throw std::invalid_argument("transfer: the source and target value sizes differ");
  std::span<double> t = target.x()->mutable_array();
  std::copy_n(values.begin(), std::min(values.size(), t.size()), t.begin());
  target.x()->scatter_fwd();
}

} // namespace liquepipe
