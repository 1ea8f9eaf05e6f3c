// liquepipe — the 3D domain of issue 38: a rigid cylindrical pipe in a box
// of soil, meshed by gmsh (OpenCASCADE) into curved 10-node tetrahedra.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include <mpi.h>

#include "common/dolfinx_fwd.h"

namespace liquepipe::meshing
{

/// Facet tags of the box (stable; the values shared with the 2D tank's
/// BoundaryTag mean the same boundaries).
enum BoxTag : int
{
  box_bottom = 1,          ///< y = 0
  box_side_wall = 2,       ///< x = 0 and x = width
  box_free_surface = 3,    ///< y = height
  box_pipe = 4,            ///< the pipe's cylindrical surface
  box_symmetry = 5,        ///< x = pipe_x (half_width only)
  box_pipe_end = 7,        ///< the pipe's end faces (a pipe ending inside the box)
  box_end_wall = 8,        ///< z = 0 and z = length (z = length only with half_length)
  box_length_symmetry = 9  ///< z = 0, the pipe's mid-length plane (half_length only)
};

/// @brief A box 0 <= x <= width (across), 0 <= y <= height (up, the soil
/// surface at y = height), 0 <= z <= length (along the pipe), holding a
/// cylinder of diameter D with its axis along z through (pipe_x, pipe_y),
/// centred in z, pipe_length long: ending inside the box (a finite pipe
/// with end faces) or spanning it (pipe_length = length). All lengths in
/// metres.
///
/// Symmetry: `half_length` meshes z in [0, length/2] only, the plane z = 0
/// being the pipe's mid-length plane (any motion in the cross-section);
/// `half_width` meshes x >= pipe_x only (vertical motion, pipe_x =
/// width/2).
struct BoxGeometry
{
  double width = 0.8;   ///< [m]
  double height = 0.4;  ///< soil depth [m]
  double length = 0.6;  ///< along the pipe [m]
  double pipe_x = 0.4;  ///< [m]
  double pipe_y = 0.1;  ///< [m]
  double pipe_diameter = 0.03; ///< D [m]
  double pipe_length = 0.3;    ///< L_p [m], at most length
  bool half_length = false;
  bool half_width = false;
  /// Mesh edges round the pipe's circumference, 8..1000 (size pi D / n,
  /// the same along the axis: the elements are isotropic).
  int pipe_segments = 24;
  double far_size = 0.05;       ///< element size far from the pipe [m]
  /// Distance from the pipe over which the size grows to far_size [m]; 0
  /// selects 2 D.
  double grading_distance = 0;
  int order = 2; ///< geometry order (2: curved, boundary nodes on the cylinder)
  /// 0: unstructured tetrahedra. n > 0 (a pipe spanning the box only): the
  /// cross-section's triangle mesh extruded along z in n equal layers, each
  /// prism split into three tetrahedra. The plane-strain slab needs a layer
  /// or two, where isotropic tetrahedra would need the pipe's element size
  /// along z too.
  int layers = 0;

  /// True when the pipe spans the whole length (no end faces).
  bool spans() const;
};

/// Bound on the cells validate() accepts (without --force): 1.5 M
/// tetrahedra, about 7 M P2/P1 unknowns.
constexpr double default_max_box_cells = 1.5e6;

/// @brief Cells gmsh will make, estimated from the size field (a regular
/// tetrahedron of edge h has volume h^3 / (6 sqrt 2)).
double estimate_cells(const BoxGeometry& g);

/// @brief Check the geometry; throws std::invalid_argument naming the
/// field, its value and the allowed range: positive finite sizes, the pipe
/// inside the box with at least one element of soil round it, pipe_length
/// in (0, length], half_width only with pipe_x = width/2, segments in
/// range, the estimated cells within the bound (max_cells).
void validate(const BoxGeometry& g, double max_cells = default_max_box_cells);

/// A distributed tetrahedral mesh of the box with its facet tags (BoxTag).
struct BoxDomain
{
  std::shared_ptr<dolfinx::mesh::Mesh> mesh;
  std::shared_ptr<dolfinx::mesh::MeshTags<std::int32_t>> facet_tags;
  BoxGeometry geometry;
  /// The pipe's extent along z in the mesh [m] (from 0 with half_length).
  std::array<double, 2> pipe_z;
};

/// @brief Mesh the box on rank 0 of `comm` and distribute it (collective).
BoxDomain build_box(MPI_Comm comm, const BoxGeometry& g,
                    double max_cells = default_max_box_cells);

} // namespace liquepipe::meshing
