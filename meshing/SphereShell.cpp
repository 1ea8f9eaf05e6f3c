// liquepipe — gmsh (OpenCASCADE) mesh of a sphere inside a concentric sphere.
#include "meshing/SphereShell.h"
#include "meshing/GmshSession.h"

#include <algorithm>
#include <cmath>
#include <numbers>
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
namespace
{
/// Cells and tagged boundary triangles in dolfinx input order, on rank 0.
struct TetMesh
{
  std::vector<double> x;            ///< (nodes, 3) row-major
  std::vector<std::int64_t> cells;  ///< (cells, 4 or 10)
  std::vector<std::int64_t> facets; ///< (facets, 3 or 6)
  std::vector<std::int32_t> tags;   ///< SphereShellTag per facet
};

double inner_size(const SphereShellGeometry& g)
{
  return 2 * std::numbers::pi * g.inner_radius / g.inner_segments;
}

/// The shell b minus a as one OpenCASCADE volume, its two surfaces tagged by
/// their radius (the boolean cut renumbers them), and a size growing
/// linearly in r from the inner size to outer_size.
void build_model(const SphereShellGeometry& g)
{
  namespace occ = gmsh::model::occ;
  const int outer = occ::addSphere(0, 0, 0, g.outer_radius);
  const int inner = occ::addSphere(0, 0, 0, g.inner_radius);
  gmsh::vectorpair shell;
  std::vector<gmsh::vectorpair> map;
  occ::cut({{3, outer}}, {{3, inner}}, shell, map);
  occ::synchronize();
  if (shell.size() != 1)
    throw std::runtime_error("the boolean cut gave " + std::to_string(shell.size())
                             + " volumes, expected 1");
  gmsh::model::addPhysicalGroup(3, {shell[0].second}, 1);
  gmsh::vectorpair surfaces;
  gmsh::model::getBoundary(shell, surfaces, false, false, false);
  std::vector<int> inner_surfaces, outer_surfaces;
  const double r_mid = 0.5 * (g.inner_radius + g.outer_radius);
  for (auto [dim, tag] : surfaces)
  {
    double xmin, ymin, zmin, xmax, ymax, zmax;
    gmsh::model::getBoundingBox(dim, std::abs(tag), xmin, ymin, zmin, xmax, ymax, zmax);
    (0.5 * (xmax - xmin) < r_mid ? inner_surfaces : outer_surfaces).push_back(std::abs(tag));
  }
  gmsh::model::addPhysicalGroup(2, inner_surfaces, SphereShellTag::inner_sphere);
  gmsh::model::addPhysicalGroup(2, outer_surfaces, SphereShellTag::outer_sphere);

  namespace field = gmsh::model::mesh::field;
  const double h0 = inner_size(g), h1 = g.outer_size;
  const int size = field::add("MathEval");
  const std::string r = "Sqrt(x*x + y*y + z*z)";
  field::setString(size, "F", std::to_string(h0) + " + (" + std::to_string(h1 - h0) + ") * ("
                                  + r + " - " + std::to_string(g.inner_radius) + ") / "
                                  + std::to_string(g.outer_radius - g.inner_radius));
  field::setAsBackgroundMesh(size);
  gmsh::option::setNumber("Mesh.MeshSizeExtendFromBoundary", 0);
  gmsh::option::setNumber("Mesh.MeshSizeFromPoints", 0);
  gmsh::option::setNumber("Mesh.MeshSizeFromCurvature", 0);
}

/// Mesh the model (order 2: the mid-edge nodes of boundary edges on the
/// exact spheres) and renumber the nodes that cells use from 0.
TetMesh generate(int order)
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
  for (int tag : {int(SphereShellTag::inner_sphere), int(SphereShellTag::outer_sphere)})
  {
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
} // namespace

//-----------------------------------------------------------------------------
void validate(const SphereShellGeometry& g)
{
  auto fail = [](const std::string& msg) { throw std::invalid_argument("SphereShellGeometry." + msg); };
  for (auto [name, v] : {std::pair{"inner_radius", g.inner_radius},
                         std::pair{"outer_radius", g.outer_radius},
                         std::pair{"outer_size", g.outer_size}})
    if (!std::isfinite(v) or v <= 0)
      fail(std::string(name) + " = " + std::to_string(v) + " must be a finite number > 0 [m]");
  if (g.outer_radius <= g.inner_radius * (1 + 1e-9))
    fail("outer_radius = " + std::to_string(g.outer_radius)
         + " must exceed inner_radius = " + std::to_string(g.inner_radius));
  if (g.inner_segments < 8 or g.inner_segments > 1000)
    fail("inner_segments = " + std::to_string(g.inner_segments) + " must be in [8, 1000]");
  if (g.order != 1 and g.order != 2)
    fail("order = " + std::to_string(g.order) + " must be 1 or 2");
  if (g.outer_size > g.outer_radius - g.inner_radius)
    fail("outer_size = " + std::to_string(g.outer_size)
         + " must be at most the gap outer_radius - inner_radius");
}

SphereShellDomain build_sphere_shell(MPI_Comm comm, const SphereShellGeometry& g)
{
  validate(g);
  TetMesh m;
  std::string error;
  if (dolfinx::MPI::rank(comm) == 0)
  {
    try
    {
      GmshSession session("sphere_shell");
      try
      {
        build_model(g);
        m = generate(g.order);
      }
      catch (const std::string& e) // gmsh 4.8 throws its message as a string
      {
        throw std::runtime_error(e);
      }
    }
    catch (const std::exception& e)
    {
      error = std::string("liquepipe::meshing: gmsh failed to mesh 'sphere_shell': ") + e.what();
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

  const int per_cell = g.order == 1 ? 4 : 10;
  const dolfinx::fem::CoordinateElement cmap(dolfinx::mesh::CellType::tetrahedron, g.order);
  const std::size_t nodes = m.x.size() / 3;
  auto mesh = std::make_shared<dolfinx::mesh::Mesh>(dolfinx::mesh::create_mesh(
      comm, dolfinx::graph::regular_adjacency_list(std::move(m.cells), per_cell), cmap, m.x,
      {nodes, 3}, dolfinx::mesh::GhostMode::none));
  mesh->topology_mutable().create_entities(2);
  mesh->topology_mutable().create_connectivity(2, 3);
  auto [entities, values] = dolfinx::io::xdmf_utils::distribute_entity_data(*mesh, 2, m.facets, m.tags);
  auto tags = std::make_shared<dolfinx::mesh::MeshTags<std::int32_t>>(dolfinx::mesh::create_meshtags(
      mesh, 2, dolfinx::graph::regular_adjacency_list(std::move(entities), 3),
      std::span<const std::int32_t>(values)));
  tags->name = "facet_tags";
  return {mesh, tags};
}

} // namespace liquepipe::meshing
