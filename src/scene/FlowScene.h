// liquepipe — reading the flow parts of a scene ([domain], [fluid],
// [regularization], [solver]) into parameter structs.
#pragma once

#include "meshing/PipeMeshes.h"
#include "flow/BinghamStokes.h"
#include "flow/MeshAdaptation.h"
#include "scene/Scene.h"

#include <string>
#include <variant>

namespace liquepipe::io
{

/// @brief The geometry of a flow scene: a tank (full or half) or an annulus.
struct DomainSpec
{
  std::string kind; ///< "tank", "half_tank" or "annulus"
  meshing::TankGeometry tank;
  meshing::AnnulusGeometry annulus;
  double pipe_diameter() const
  {
    return kind == "annulus" ? 2 * annulus.inner_radius : tank.pipe_diameter;
  }
};

/// Uniform rheology of a scene's fluid [Pa s], [Pa].
struct FluidSpec
{
  double viscosity = 0;
  double yield_stress = 0;
};

/// @brief Read [domain]; geometry errors (pipe outside the tank, touching a
/// wall, non-positive sizes) are reported as SceneError before gmsh runs.
DomainSpec read_domain(Scene& scene);

/// @brief Read [fluid] (density, gravity) and [regularization], [solver]
/// (with [interior_point] and [augmented_lagrangian]; the interior point's
/// keys are refused unless solver.method = "interior_point").
FlowParameters read_flow_parameters(Scene& scene);

/// @brief Read [augmented_lagrangian] (ALG2's r, tolerances, limits).
AugmentedLagrangianParameters read_augmented_lagrangian(Scene& scene);

/// @brief Refuse a solver.lu_package that cannot factorise a flow on
/// `ranks` MPI ranks ("umfpack" and "klu", SuiteSparse's, run on one rank
/// only), naming the scene `file`, the key, the value and what works.
/// @throws SceneError
void check_lu_package(const std::string& file, const FlowParameters& p, int ranks);

/// @brief Read the uniform viscosity and yield stress of [fluid].
FluidSpec read_fluid(Scene& scene);

/// @brief A geometry validation message with the struct fields
/// (TankGeometry.pipe_x) renamed to the scene keys (domain.pipe_x).
std::string scene_keys(std::string message);

/// @brief Build the mesh of a domain spec (collective).
meshing::Domain build_domain(MPI_Comm comm, const DomainSpec& spec);

/// @brief Read [adaptivity]: uniform mesh sequencing or adaptive cycles of
/// a drag scene (adaptive cycles need a full tank).
MeshSequenceParameters read_mesh_sequence(Scene& scene, const DomainSpec& domain);

/// @brief A mesh of the sequence (collective): the spec's sizes scaled by
/// `size_factor` (pipe edges / f rounded to a multiple of 4, far or outer
/// size x f), or adaptive sizes from `map` (tank only).
meshing::Domain build_domain(MPI_Comm comm, const DomainSpec& spec,
                             double size_factor, const SizeMap* map);

} // namespace liquepipe::io
