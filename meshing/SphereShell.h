// liquepipe — the 3D verification domain of issue 38: a sphere at the centre
// of a concentric spherical container (the 3D twin of the annulus), meshed
// by gmsh (OpenCASCADE) into curved 10-node tetrahedra.
#pragma once

#include <cstdint>
#include <memory>

#include <mpi.h>

#include "common/dolfinx_fwd.h"

namespace liquepipe::meshing
{

/// Facet tags of the sphere shell (stable: forms/stokes3d.py integrates
/// over tag 1).
enum SphereShellTag : int
{
  inner_sphere = 1, ///< the sphere r = inner_radius
  outer_sphere = 2  ///< the container r = outer_radius
};

/// @brief The fluid between a sphere of radius a and a concentric sphere of
/// radius b > a, centred at the origin. All lengths in metres.
struct SphereShellGeometry
{
  double inner_radius = 0.5; ///< sphere radius a [m]
  double outer_radius = 1.0; ///< container radius b [m]
  /// Mesh edges around a great circle of the inner sphere, 8..1000 (edge
  /// size 2 pi a / n); the size grows linearly in r to outer_size.
  int inner_segments = 16;
  double outer_size = 0.2; ///< element size at the container [m]
  /// Geometry order: 2 = curved 10-node tetrahedra with their boundary
  /// nodes on the exact spheres, 1 = straight 4-node tetrahedra.
  int order = 2;
};

/// @brief Check the geometry: finite positive sizes, a < b, segments in
/// range, order 1 or 2, outer_size at most b - a; throws
/// std::invalid_argument naming the field, its value and the allowed range.
void validate(const SphereShellGeometry& g);

/// A distributed tetrahedral mesh of the shell with its facet tags.
struct SphereShellDomain
{
  std::shared_ptr<dolfinx::mesh::Mesh> mesh; ///< tetrahedra, gdim 3
  /// Facet tags with the values of SphereShellTag (interior facets untagged).
  std::shared_ptr<dolfinx::mesh::MeshTags<std::int32_t>> facet_tags;
};

/// @brief Mesh the shell on rank 0 of `comm` and distribute it (collective).
/// Throws std::runtime_error on every rank if gmsh fails.
SphereShellDomain build_sphere_shell(MPI_Comm comm, const SphereShellGeometry& g);

} // namespace liquepipe::meshing
