// liquepipe — gmsh (OpenCASCADE) mesh of a pipe in a box of soil.
#include "meshing/PipeBox.h"
#include "meshing/TetMesh.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmsh.h>

namespace liquepipe::meshing
{
namespace
{
double pipe_size(const BoxGeometry& g) { return std::numbers::pi * g.pipe_diameter / g.pipe_segments; }
double grading(const BoxGeometry& g)
{
  return g.grading_distance > 0 ? g.grading_distance : 2 * g.pipe_diameter;
}
/// The meshed extent along z and the pipe's part of it.
double meshed_length(const BoxGeometry& g) { return g.half_length ? g.length / 2 : g.length; }
std::array<double, 2> pipe_extent(const BoxGeometry& g)
{
  if (g.half_length)
    return {0.0, g.pipe_length / 2};
  return {(g.length - g.pipe_length) / 2, (g.length + g.pipe_length) / 2};
}

std::string str(double v)
{
  std::ostringstream s;
  s << v;
  return s.str();
}

/// Distance from a point to the pipe (a finite cylinder) [m].
double distance_to_pipe(const BoxGeometry& g, double x, double y, double z)
{
  const auto [z0, z1] = pipe_extent(g);
  const double radial = std::hypot(x - g.pipe_x, y - g.pipe_y) - g.pipe_diameter / 2;
  const double axial = std::max({z0 - z, z - z1, 0.0});
  return std::hypot(std::max(radial, 0.0), axial);
}

/// The box minus the cylinder, its surfaces tagged by where they lie (the
/// boolean cut renumbers them), and the size field: pi D / n on the pipe,
/// growing linearly to far_size over the grading distance.
void build_model(const BoxGeometry& g)
{
  namespace occ = gmsh::model::occ;
  const double x0 = g.half_width ? g.pipe_x : 0.0, zl = meshed_length(g);
  gmsh::vectorpair soil;
  std::vector<gmsh::vectorpair> map;
  if (g.layers > 0)
  {
    // The cross-section (the rectangle minus the disc) extruded in layers.
    const int rectangle = occ::addRectangle(x0, 0, 0, g.width - x0, g.height);
    const int disc = occ::addDisk(g.pipe_x, g.pipe_y, 0, g.pipe_diameter / 2, g.pipe_diameter / 2);
    gmsh::vectorpair face;
    occ::cut({{2, rectangle}}, {{2, disc}}, face, map);
    if (face.size() != 1)
      throw std::runtime_error("the cross-section's boolean cut gave " + std::to_string(face.size())
                               + " faces, expected 1");
    gmsh::vectorpair extruded;
    occ::extrude(face, 0, 0, zl, extruded, {g.layers}, {}, false);
    for (auto dt : extruded)
      if (dt.first == 3)
        soil.push_back(dt);
  }
  else
  {
    const int box = occ::addBox(x0, 0, 0, g.width - x0, g.height, zl);
    auto [z0, z1] = pipe_extent(g);
    // A cylinder that leaves the box is cut through its faces cleanly when
    // it sticks out of them, not when its end lies in a face.
    const double out = 0.1 * zl;
    if (g.spans())
      z0 = -out, z1 = zl + out;
    else if (g.half_length)
      z0 = -out;
    const int pipe = occ::addCylinder(g.pipe_x, g.pipe_y, z0, 0, 0, z1 - z0, g.pipe_diameter / 2);
    occ::cut({{3, box}}, {{3, pipe}}, soil, map);
  }
  occ::synchronize();
  if (soil.size() != 1)
    throw std::runtime_error("the model has " + std::to_string(soil.size())
                             + " volumes, expected 1");
  gmsh::model::addPhysicalGroup(3, {soil[0].second}, 1);

  gmsh::vectorpair surfaces;
  gmsh::model::getBoundary(soil, surfaces, false, false, false);
  std::map<int, std::vector<int>> groups;
  const double tol = 1e-6 * std::max({g.width, g.height, g.length});
  auto near = [tol](double a, double b) { return std::abs(a - b) < 10 * tol; };
  for (auto [dim, tag] : surfaces)
  {
    double xmin, ymin, zmin, xmax, ymax, zmax;
    gmsh::model::getBoundingBox(dim, std::abs(tag), xmin, ymin, zmin, xmax, ymax, zmax);
    int group;
    if (near(zmin, zmax))
      group = near(zmin, 0) ? (g.half_length ? box_length_symmetry : box_end_wall)
              : near(zmin, zl) ? box_end_wall
                               : box_pipe_end;
    else if (near(xmin, xmax))
      group = near(xmin, 0) or near(xmin, g.width) ? box_side_wall : box_symmetry;
    else if (near(ymin, ymax))
      group = near(ymin, 0) ? box_bottom : box_free_surface;
    else
      group = box_pipe;
    groups[group].push_back(std::abs(tag));
  }
  std::vector<double> pipe_surfaces;
  for (auto& [group, tags] : groups)
  {
    gmsh::model::addPhysicalGroup(2, tags, group);
    if (group == box_pipe or group == box_pipe_end)
      pipe_surfaces.insert(pipe_surfaces.end(), tags.begin(), tags.end());
  }
  if (!groups.count(box_pipe))
    throw std::runtime_error("no pipe surface in the model");

  namespace field = gmsh::model::mesh::field;
  const int distance = field::add("Distance");
  field::setNumbers(distance, "SurfacesList", pipe_surfaces);
  const int size = field::add("Threshold");
  field::setNumber(size, "InField", distance);
  field::setNumber(size, "SizeMin", pipe_size(g));
  field::setNumber(size, "SizeMax", g.far_size);
  field::setNumber(size, "DistMin", 0);
  field::setNumber(size, "DistMax", grading(g));
  field::setAsBackgroundMesh(size);
  gmsh::option::setNumber("Mesh.MeshSizeExtendFromBoundary", 0);
  gmsh::option::setNumber("Mesh.MeshSizeFromPoints", 0);
  gmsh::option::setNumber("Mesh.MeshSizeFromCurvature", 0);
}
} // namespace

bool BoxGeometry::spans() const { return pipe_length >= length * (1 - 1e-9); }

double estimate_cells(const BoxGeometry& g)
{
  if (g.layers > 0)
  {
    // The cross-section's triangles (area / (sqrt 3 / 4 h^2)), 3 tetrahedra
    // per prism, per layer.
    const int n = 200;
    const double x0 = g.half_width ? g.pipe_x : 0.0;
    const double dx = (g.width - x0) / n, dy = g.height / n;
    const double h0 = pipe_size(g), G = grading(g), r = g.pipe_diameter / 2;
    double triangles = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
      {
        const double d = std::hypot(x0 + (i + 0.5) * dx - g.pipe_x, (j + 0.5) * dy - g.pipe_y) - r;
        if (d < 0)
          continue;
        const double h = d >= G ? g.far_size : h0 + (g.far_size - h0) * d / G;
        triangles += dx * dy / (std::sqrt(3.0) / 4 * h * h);
      }
    return 3 * triangles * g.layers;
  }
  // The size field integrated on a grid of 48^3 points: cells = sum of
  // volume / (h^3 / (6 sqrt 2)).
  const int n = 48;
  const double x0 = g.half_width ? g.pipe_x : 0.0, zl = meshed_length(g);
  const double dx = (g.width - x0) / n, dy = g.height / n, dz = zl / n;
  const double h0 = pipe_size(g), G = grading(g), r = g.pipe_diameter / 2;
  const auto [z0, z1] = pipe_extent(g);
  double cells = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
      {
        const double x = x0 + (i + 0.5) * dx, y = (j + 0.5) * dy, z = (k + 0.5) * dz;
        if (std::hypot(x - g.pipe_x, y - g.pipe_y) < r and z > z0 and z < z1)
          continue;
        const double d = distance_to_pipe(g, x, y, z);
        const double h = d >= G ? g.far_size : h0 + (g.far_size - h0) * d / G;
        cells += dx * dy * dz / (h * h * h / (6 * std::sqrt(2.0)));
      }
  return cells;
}

void validate(const BoxGeometry& g, double max_cells)
{
  auto fail = [](const std::string& msg) { throw std::invalid_argument("domain." + msg); };
  for (auto [name, v] : {std::pair{"width", g.width}, std::pair{"height", g.height},
                         std::pair{"length", g.length}, std::pair{"pipe_diameter", g.pipe_diameter},
                         std::pair{"pipe_length", g.pipe_length},
                         std::pair{"far_size", g.far_size}})
    if (!std::isfinite(v) or v <= 0)
      fail(std::string(name) + " = " + str(v) + " must be a finite number > 0 [m]");
  if (!std::isfinite(g.grading_distance) or g.grading_distance < 0)
    fail("grading_distance = " + str(g.grading_distance) + " must be >= 0 [m] (0: 2 D)");
  if (g.pipe_segments < 8 or g.pipe_segments > 1000)
    fail("pipe_segments = " + std::to_string(g.pipe_segments) + " must be in [8, 1000]");
  if (g.order != 1 and g.order != 2)
    fail("order = " + std::to_string(g.order) + " must be 1 or 2");
  if (g.pipe_length > g.length * (1 + 1e-9))
    fail("pipe_length = " + str(g.pipe_length) + " is longer than the box, length = "
         + str(g.length) + " (allowed: 0 < pipe_length <= length; = length spans the box)");
  const double r = g.pipe_diameter / 2, h = pipe_size(g);
  // At least one pipe-sized element of soil between the pipe and each face.
  if (!(g.pipe_x - r >= h or g.half_width) or g.pipe_x + r + h > g.width)
    fail("pipe_x = " + str(g.pipe_x) + " puts the pipe (D = " + str(g.pipe_diameter)
         + ") outside the box or against its side walls: allowed " + str(r + h) + " <= pipe_x <= "
         + str(g.width - r - h) + " (width = " + str(g.width) + ")");
  if (g.pipe_y - r < h or g.pipe_y + r + h > g.height)
    fail("pipe_y = " + str(g.pipe_y) + " puts the pipe (D = " + str(g.pipe_diameter)
         + ") outside the soil or against its bottom or surface: allowed " + str(r + h)
         + " <= pipe_y <= " + str(g.height - r - h) + " (height = " + str(g.height) + ")");
  if (!g.spans() and (g.length - g.pipe_length) / 2 < h)
    fail("pipe_length = " + str(g.pipe_length) + " leaves less than one element (" + str(h)
         + " m) between the pipe's ends and the end walls; use pipe_length = length = "
         + str(g.length) + " for a pipe spanning the box, or at most " + str(g.length - 2 * h));
  if (g.layers < 0 or g.layers > 10000)
    fail("layers = " + std::to_string(g.layers) + " must be in [0, 10000] (0: unstructured)");
  if (g.layers > 0 and !g.spans())
    fail("layers = " + std::to_string(g.layers)
         + " (an extruded mesh) needs a pipe spanning the box, pipe_length = length = "
         + str(g.length) + "; pipe_length is " + str(g.pipe_length));
  if (g.half_width and std::abs(g.pipe_x - g.width / 2) > 1e-9 * g.width)
    fail("symmetry = \"vertical\" needs the pipe at mid-width: pipe_x = " + str(g.pipe_x)
         + ", width / 2 = " + str(g.width / 2));
  const double cells = estimate_cells(g);
  if (cells > max_cells)
    throw std::invalid_argument("[domain]: the mesh would have about " + str(std::round(cells)) + " cells, more than the bound "
         + str(max_cells) + ": coarsen pipe_segments = " + std::to_string(g.pipe_segments)
         + " or far_size = " + str(g.far_size)
         + ", use a symmetry plane, or pass --force to mesh it anyway");
}

BoxDomain build_box(MPI_Comm comm, const BoxGeometry& g, double max_cells)
{
  validate(g, max_cells);
  TetDomain d = build_tets(comm, "pipe_box", g.order,
                           [&]
                           {
                             build_model(g);
                             return generate_tets(
                                 g.order, {box_bottom, box_side_wall, box_free_surface, box_pipe,
                                           box_symmetry, box_pipe_end, box_end_wall,
                                           box_length_symmetry});
                           });
  return {d.mesh, d.facet_tags, g, pipe_extent(g)};
}

} // namespace liquepipe::meshing
