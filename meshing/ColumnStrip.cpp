#include "meshing/ColumnStrip.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

#include <dolfinx/mesh/Mesh.h>
#include <dolfinx/mesh/MeshTags.h>
#include <dolfinx/mesh/generation.h>
#include <dolfinx/mesh/utils.h>
#include <xtensor/xtensor.hpp>
#include <xtensor/xview.hpp>

namespace liquepipe::meshing
{

Domain build_column_strip(MPI_Comm comm, double width, const std::vector<double>& depths)
{
  assert(depths.size() >= 2 and depths.front() == 0);
  const double H = depths.back();
  const std::size_t rows = depths.size() - 1;
  Domain d;
  d.mesh = std::make_shared<dolfinx::mesh::Mesh>(dolfinx::mesh::create_rectangle(
      comm, {{{0.0, 0.0}, {width, H}}}, {1, rows}, dolfinx::mesh::CellType::quadrilateral,
      dolfinx::mesh::GhostMode::none));
  // Row j of the uniform mesh (y = j H/rows) moves to y = H - depths[rows - j].
  std::span<double> x = d.mesh->geometry().x();
  for (std::size_t i = 0; i < x.size(); i += 3)
  {
    const auto j = std::size_t(std::lround(x[i + 1] / H * double(rows)));
    x[i + 1] = H - depths[rows - j];
  }
  const double eps = 1e-10 * std::max(width, H);
  std::vector<std::pair<std::int32_t, int>> tagged;
  auto mark = [&](int tag, int axis, double value)
  {
    for (auto f : dolfinx::mesh::locate_entities_boundary(
             *d.mesh, 1, [&](auto&& p) -> xt::xtensor<bool, 1>
             { return xt::abs(xt::row(p, axis) - value) < eps; }))
      tagged.emplace_back(f, tag);
  };
  mark(BoundaryTag::bottom, 1, 0.0);
  mark(BoundaryTag::free_surface, 1, H);
  mark(BoundaryTag::side_wall, 0, 0.0);
  mark(BoundaryTag::side_wall, 0, width);
  std::sort(tagged.begin(), tagged.end());
  std::vector<std::int32_t> indices, values;
  for (auto [f, t] : tagged)
    if (indices.empty() or indices.back() != f)
      indices.push_back(f), values.push_back(t);
  d.facet_tags = std::make_shared<dolfinx::mesh::MeshTags<std::int32_t>>(d.mesh, 1, indices,
                                                                          values);
  d.pipe_centre = {std::nan(""), std::nan("")};
  d.pipe_radius = 0;
  return d;
}

} // namespace liquepipe::meshing
