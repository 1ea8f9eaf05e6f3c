// liquepipe — what the 3D mesh builders share: a gmsh tetrahedral mesh read
// out in dolfinx's node order on rank 0, and its distribution (issue 38).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <mpi.h>

#include "common/dolfinx_fwd.h"

namespace liquepipe::meshing
{

/// Cells and tagged boundary triangles in dolfinx input order, on rank 0.
struct TetMesh
{
  std::vector<double> x;            ///< (nodes, 3) row-major
  std::vector<std::int64_t> cells;  ///< (cells, 4 or 10)
  std::vector<std::int64_t> facets; ///< (facets, 3 or 6)
  std::vector<std::int32_t> tags;   ///< the physical group of each facet
};

/// A distributed tetrahedral mesh with its facet tags.
struct TetDomain
{
  std::shared_ptr<dolfinx::mesh::Mesh> mesh; ///< tetrahedra, gdim 3
  /// Facet tags (the physical groups' values; interior facets untagged).
  std::shared_ptr<dolfinx::mesh::MeshTags<std::int32_t>> facet_tags;
};

/// @brief Mesh the current gmsh model in 3D (order 2: mid-edge nodes of
/// boundary edges on the exact surfaces) and read it out: the nodes that
/// tetrahedra use, numbered from 0, and the triangles of the 2D physical
/// groups `facet_groups`, each tagged with its group's value.
TetMesh generate_tets(int order, const std::vector<int>& facet_groups);

/// @brief On rank 0 of `comm` open a gmsh session named `name` and run
/// `build` (which makes a model and returns generate_tets() of it); then
/// distribute the mesh (collective). A gmsh failure is thrown as
/// std::runtime_error on every rank, naming the model and gmsh's message.
TetDomain build_tets(MPI_Comm comm, const std::string& name, int order,
                     const std::function<TetMesh()>& build);

} // namespace liquepipe::meshing
