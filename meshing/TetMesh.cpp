// liquepipe — gmsh tetrahedral meshes read out and distributed (the 3D
// builders' shared part).
#include "meshing/TetMesh.h"
#include "meshing/GmshSession.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include <dolfinx/common/MPI.h>
#include <dolfinx/fem/CoordinateElement.h>
#include <dolfinx/graph/AdjacencyList.h>
#include <dolfinx/io/cells.h>
#include <dolfinx/io/xdmf_utils.h>
#include <dolfinx/mesh/Mesh.h>
#include <dolfinx/mesh/MeshTags.h>
#include <dolfinx/mesh/Topology.h>
#include <dolfinx/mesh/cell_types.h>
#include <dolfinx/mesh/utils.h>

#include <gmsh.h>

namespace liquepipe::meshing
{

TetMesh generate_tets(int order, const std::vector<int>& facet_groups)
{
  gmsh::model::mesh::generate(3);
  if (order == 2)
    gmsh::model::mesh::setOrder(2);
  // gmsh element types: 4-node tet 4, 10-node tet 11; 3-node triangle 2,
  // 6-node triangle 9.
  const int tet_type = order == 1 ? 4 : 11, tri_type = order == 1 ? 2 : 9;
  const std::size_t per_cell = order == 1 ? 4 : 10, per_facet = order == 1 ? 3 : 6;

  std::vector<std::size_t> element_tags, cell_nodes;
  gmsh::model::mesh::getElementsByType(tet_type, element_tags, cell_nodes, -1);
  std::vector<std::size_t> node_tags;
  std::vector<double> xyz, param;
  gmsh::model::mesh::getNodes(node_tags, xyz, param, -1, -1, false, false);
  std::size_t top = 0;
  for (auto t : node_tags)
    top = std::max(top, t);
  std::vector<std::int64_t> index(top + 1, -1);
  for (auto t : cell_nodes)
    index.at(t) = 0;
  TetMesh m;
  std::int64_t next = 0;
  for (std::size_t i = 0; i < node_tags.size(); ++i)
    if (index[node_tags[i]] == 0)
    {
      index[node_tags[i]] = -2 - next++; // mark as numbered
      m.x.insert(m.x.end(), xyz.begin() + 3 * i, xyz.begin() + 3 * i + 3);
    }
  auto renumber = [&](const std::vector<std::size_t>& nodes)
  {
    std::vector<std::int64_t> out(nodes.size());
    for (std::size_t k = 0; k < nodes.size(); ++k)
    {
      const std::int64_t v = index.at(nodes[k]);
      if (v > -2)
        throw std::runtime_error("gmsh element refers to a node of no tetrahedron");
      out[k] = -2 - v;
    }
    return out;
  };
  m.cells = dolfinx::io::cells::apply_permutation(
      renumber(cell_nodes), {cell_nodes.size() / per_cell, per_cell},
      dolfinx::io::cells::perm_gmsh(dolfinx::mesh::CellType::tetrahedron, per_cell));

  std::vector<std::size_t> facet_nodes;
  gmsh::vectorpair present;
  gmsh::model::getPhysicalGroups(present, 2);
  for (int tag : facet_groups)
  {
    // A group the model does not have (a symmetry plane not used) is skipped.
    if (std::none_of(present.begin(), present.end(), [tag](auto g) { return g.second == tag; }))
      continue;
    std::vector<int> entities;
    gmsh::model::getEntitiesForPhysicalGroup(2, tag, entities);
    for (int e : entities)
    {
      std::vector<std::size_t> tri_tags, tri_nodes;
      gmsh::model::mesh::getElementsByType(tri_type, tri_tags, tri_nodes, e);
      facet_nodes.insert(facet_nodes.end(), tri_nodes.begin(), tri_nodes.end());
      m.tags.insert(m.tags.end(), tri_tags.size(), tag);
    }
  }
  m.facets = dolfinx::io::cells::apply_permutation(
      renumber(facet_nodes), {facet_nodes.size() / per_facet, per_facet},
      dolfinx::io::cells::perm_gmsh(dolfinx::mesh::CellType::triangle, per_facet));
  return m;
}

TetDomain build_tets(MPI_Comm comm, const std::string& name, int order,
                     const std::function<TetMesh()>& build)
{
  TetMesh m;
  std::string error;
  if (dolfinx::MPI::rank(comm) == 0)
  {
    try
    {
      GmshSession session(name);
      try
      {
        m = build();
      }
      catch (const std::string& e) // gmsh 4.8 throws its message as a string
      {
        throw std::runtime_error(e);
      }
    }
    catch (const std::exception& e)
    {
      error = "liquepipe::meshing: gmsh failed to mesh '" + name + "': " + e.what();
    }
  }
  // Every rank throws, not only rank 0: the others would wait in create_mesh.
  int length = int(error.size());
  MPI_Bcast(&length, 1, MPI_INT, 0, comm);
  if (length > 0)
  {
    error.resize(length);
    MPI_Bcast(error.data(), length, MPI_CHAR, 0, comm);
    throw std::runtime_error(error);
  }

  const int per_cell = order == 1 ? 4 : 10;
  const dolfinx::fem::CoordinateElement cmap(dolfinx::mesh::CellType::tetrahedron, order);
  const std::size_t nodes = m.x.size() / 3;
  auto mesh = std::make_shared<dolfinx::mesh::Mesh>(dolfinx::mesh::create_mesh(
      comm, dolfinx::graph::regular_adjacency_list(std::move(m.cells), per_cell), cmap, m.x,
      {nodes, 3}, dolfinx::mesh::GhostMode::none));
  mesh->topology_mutable().create_entities(2);
  mesh->topology_mutable().create_connectivity(2, 3);
  auto [entities, values]
      = dolfinx::io::xdmf_utils::distribute_entity_data(*mesh, 2, m.facets, m.tags);
  auto tags = std::make_shared<dolfinx::mesh::MeshTags<std::int32_t>>(
      dolfinx::mesh::create_meshtags(mesh, 2,
                                     dolfinx::graph::regular_adjacency_list(std::move(entities), 3),
                                     std::span<const std::int32_t>(values)));
  tags->name = "facet_tags";
  return {mesh, tags};
}

} // namespace liquepipe::meshing
