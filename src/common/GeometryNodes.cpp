#include "common/GeometryNodes.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/DofMap.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/mesh/Mesh.h>

namespace liquepipe
{

GeometryNodeDofs dofs_at_geometry_nodes(const dolfinx::fem::FunctionSpace& V)
{
  const dolfinx::mesh::Mesh& mesh = *V.mesh();
  const auto& x_dofmap = mesh.geometry().dofmap();
  const auto& dofmap = *V.dofmap();
  std::span<const double> xg = mesh.geometry().x();
  GeometryNodeDofs r;
  const std::int32_t n_cells = x_dofmap.num_nodes();
  if (n_cells > 0 and dofmap.cell_dofs(0).size() != x_dofmap.links(0).size())
    return r;
  r.dofs.assign(xg.size() / 3, -1);
  const std::vector<double> xd = V.tabulate_dof_coordinates(false);
  for (std::int32_t c = 0; c < n_cells; ++c)
  {
    auto nodes = x_dofmap.links(c);
    auto dofs = dofmap.cell_dofs(c);
    for (std::size_t k = 0; k < nodes.size(); ++k)
    {
      r.dofs[nodes[k]] = dofs[k];
      for (int j = 0; j < 2; ++j)
        r.mismatch = std::max(r.mismatch, std::abs(xg[3 * nodes[k] + j] - xd[3 * dofs[k] + j]));
    }
  }
  if (std::find(r.dofs.begin(), r.dofs.end(), -1) != r.dofs.end())
    r.mismatch = std::numeric_limits<double>::infinity(); // a node in no cell
  return r;
}

} // namespace liquepipe
