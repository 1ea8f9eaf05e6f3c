// liquepipe — gmsh (OpenCASCADE) mesh of a sphere inside a concentric sphere.
#include "meshing/SphereShell.h"
#include "meshing/TetMesh.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>


#include <gmsh.h>

namespace liquepipe::meshing
{
namespace
{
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
  TetDomain d = build_tets(comm, "sphere_shell", g.order,
                           [&]
                           {
                             build_model(g);
                             return generate_tets(g.order, {SphereShellTag::inner_sphere,
                                                            SphereShellTag::outer_sphere});
                           });
  return {d.mesh, d.facet_tags};
}

} // namespace liquepipe::meshing
