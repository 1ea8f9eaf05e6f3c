// liquepipe — a Lagrange space's dofs at the nodes of the mesh geometry.
#pragma once

#include "common/dolfinx_fwd.h"

#include <cstdint>
#include <vector>

namespace liquepipe
{

/// The dof (block index) of a space at each geometry node, and how far the
/// dof coordinates lie from the nodes.
struct GeometryNodeDofs
{
  std::vector<std::int32_t> dofs; ///< per local geometry node (owned, then ghosts); empty: layouts differ
  double mismatch = 0;            ///< largest |x_node - x_dof| over x and y [m]
};

/// @brief The dof of V at every geometry node, through each cell's local
/// numbering: right when V's element has the coordinate element's node
/// layout (P2 on the P2 geometry), which the returned mismatch confirms.
/// Not collective.
GeometryNodeDofs dofs_at_geometry_nodes(const dolfinx::fem::FunctionSpace& V);

} // namespace liquepipe
