// liquepipe — ALE mesh motion: the fluid mesh follows the rigid pipe by a
// smooth, stiffened harmonic extension of its translation (forms/mesh_motion.py).
#pragma once

#include "meshing/PipeMeshes.h"

#include <array>
#include <string>
#include <vector>

#include <mpi.h>

namespace liquepipe
{

/// @brief Parameters of the mesh motion, dimensionless.
struct MeshMotionParameters
{
  /// Exponent s of the stiffness (R/r)^s of the extension problem: larger
  /// values keep the elements near the pipe more rigid.
  double stiffening = 2.0;
  void validate() const;
};

/// @brief Quality of the moved mesh against the mesh as generated.
struct MeshQuality
{
  /// min over cells and nodes of det J(moved)/det J(generated) of the P2 map
  double jacobian_ratio = 1;
  /// min over cells of q(moved)/q(generated), q = 4 sqrt(3) A / sum l^2 of
  /// the vertex triangle (1 for equilateral)
  double shape_ratio = 1;
  bool inverted = false; ///< some det J <= 0
  double worst() const { return std::min(jacobian_ratio, shape_ratio); }
};

/// @brief Moves the nodes of a pipe mesh so that the pipe boundary is
/// translated rigidly by d and the tank boundary stays put: x = X + d phi(X),
/// with phi solved once per mesh (phi = 1 on the pipe, 0 on the walls and the
/// free surface). Collective.
class MeshMotion
{
public:
  /// @param[in] domain mesh (P2 geometry) and facet tags, pipe at its
  /// generated position (displacement 0)
  MeshMotion(const meshing::Domain& domain, const MeshMotionParameters& parameters);

  /// @brief Place the pipe at displacement d [m] from its generated
  /// position (the nodes are set from the generated ones, so moves do not
  /// accumulate error) and return the quality of the result.
  MeshQuality move(std::array<double, 2> d);

  /// Quality of the current node positions.
  MeshQuality quality() const;

  /// Current pipe displacement from the generated position [m].
  std::array<double, 2> displacement() const { return _d; }

private:
  MeshMotionParameters _p;
  MPI_Comm _comm;
  std::shared_ptr<dolfinx::mesh::Mesh> _mesh;
  std::vector<double> _x0;     // generated node coordinates (n x 3)
  std::vector<double> _phi;    // extension at the nodes
  std::vector<double> _det0;   // generated det J, 6 per cell
  std::vector<double> _shape0; // generated vertex-triangle quality per cell
  std::array<double, 2> _d = {0, 0};
  std::vector<double> _bernstein0; // generated lower bound of det J per cell
  /// det J at the 6 nodes, a guaranteed lower bound of det J over the cell
  /// (least Bernstein coefficient of the quadratic det J) and the
  /// vertex-triangle shape quality, per cell.
  void cell_metrics(std::vector<double>& det, std::vector<double>& bernstein,
                    std::vector<double>& shape) const;
};

} // namespace liquepipe
