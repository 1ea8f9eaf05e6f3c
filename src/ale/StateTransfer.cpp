#include "ale/StateTransfer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include <dolfinx/common/IndexMap.h>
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
    : _comm(source.comm()), _n(points.size() / 3)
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
  int size;
  MPI_Comm_size(_comm, &size);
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
