// liquepipe — the Bingham flow problem on one mesh, independent of the
// nonlinear method: Taylor–Hood spaces, the rheology fields, the boundary
// conditions by facet tag, the pipe's rigid modes, the reaction force and
// the output spaces. BinghamStokes (regularised Newton), AugmentedLagrangian
// (ALG2) and InteriorPoint (the exact-yield methods) all solve on a
// FlowProblem.
#pragma once

#include "flow/FlowSolver.h"

#include <array>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <mpi.h>

namespace liquepipe
{
class PointEvaluator;

/// @brief Carries a state to a regenerated mesh block by block: a scalar
/// block of a mixed space gets the values of a function of the old mesh at
/// its dof coordinates. Blocks with the same coordinates (u_x, u_y; tensor
/// components) share one point search. Collective.
class BlockTransfer
{
public:
  /// @param[in] source the old mesh
  BlockTransfer(MPI_Comm comm, const dolfinx::mesh::Mesh& source);
  ~BlockTransfer();
  /// @brief x[block dofs] = component `component` of `source` (on the old
  /// mesh) at the block's dof coordinates.
  /// @param[in] block a scalar sub-space of the space x belongs to (block
  /// size 1: its collapsed map addresses x directly)
  void operator()(std::span<double> x, std::shared_ptr<dolfinx::fem::FunctionSpace> block,
                  const dolfinx::fem::Function<double>& source, int component);

private:
  MPI_Comm _comm;
  const dolfinx::mesh::Mesh& _source;
  std::vector<double> _coords;
  std::unique_ptr<PointEvaluator> _evaluator;
};

/// @brief Spaces, boundary conditions and force bookkeeping of a flow on
/// `domain` (see FlowSolver for the conditions by facet tag).
struct FlowProblem
{
  /// @param[in] W the (u, p, ...) space: velocity block 0, pressure block 1
  /// @param[in] S the P1 scalar space of the rheology fields
  /// @pre domain.mesh has P2 (curved) geometry
  FlowProblem(const meshing::Domain& domain,
              std::shared_ptr<dolfinx::fem::FunctionSpace> W,
              std::shared_ptr<dolfinx::fem::FunctionSpace> S,
              const FlowParameters& parameters);

  /// @brief Uniform eta [Pa s] (> 0) and tau_y [Pa] (>= 0).
  void set_uniform_rheology(double viscosity, double yield_stress);
  /// @brief The pipe-boundary Dirichlet values of the rigid velocity U [m/s].
  void set_pipe_velocity(std::array<double, 2> U);
  /// @brief The fluid's force on the (full) pipe from an assembled momentum
  /// residual (owned values; before boundary conditions): minus the residual
  /// tested with the rigid translations [N/m]. Collective.
  std::array<double, 2> reaction(std::span<const double> residual) const;
  /// @brief Full-pipe force from sums over this rank's half or full domain:
  /// the mirror half carries the same vertical force and the opposite
  /// horizontal one. Collective (sums over ranks).
  std::array<double, 2> full_pipe(std::array<double, 2> local) const;
  /// @brief x = (0, hydrostatic p = rho g (surface - y)) on W's dofs.
  void set_hydrostatic(std::span<double> x, double surface_elevation) const;
  /// @brief Rigid translation e_i at the pipe's velocity dofs (owned and
  /// ghosts), zero elsewhere, into `g` (W's layout).
  void rigid_mode(int i, std::span<double> g) const;
  /// Largest value of a P1 field over all ranks.
  double max_of(const dolfinx::fem::Function<double>& f) const;
  /// Output of (u, p) as velocity (P2) and pressure (P2 interpolation of P1).
  std::vector<std::shared_ptr<const dolfinx::fem::Function<double>>>
  velocity_pressure_output(const dolfinx::fem::Function<double>& w) const;
  /// Output of the rheology: eta and tau_y on P2.
  std::vector<std::shared_ptr<const dolfinx::fem::Function<double>>>
  rheology_output() const;

  FlowParameters parameters;
  MPI_Comm comm;
  std::shared_ptr<dolfinx::mesh::Mesh> mesh;

  /// @brief Partition-independent keys of the local (owned, then ghost)
  /// dofs of W: 3 g + c for the velocity component c (0, 1) or the pressure
  /// (c = 2) at the gmsh node g (the same on any partition of the same
  /// gmsh mesh), for checkpoints.
  std::vector<std::int64_t> dof_keys() const;
  /// @brief Store a function of W (this rank's owned dofs) by dof_keys().
  void save_function(io::StateArchive& archive, const std::string& name,
                     const dolfinx::fem::Function<double>& w) const;
  /// @brief Read back a function stored by save_function(), on any
  /// partition of the same mesh (owned and ghost dofs). Collective.
  void load_function(const io::StateArchive& archive, const std::string& name,
                     dolfinx::fem::Function<double>& w) const;
  /// @brief gmsh cell number of each local cell.
  std::span<const std::int64_t> cell_keys() const;
  /// @brief gmsh node number of each local geometry node.
  std::span<const std::int64_t> node_keys() const;
  std::shared_ptr<dolfinx::mesh::MeshTags<std::int32_t>> facet_tags;
  /// W = (u, p, ...); V collapsed velocity; S P1 (rheology); Q2 scalar P2
  /// (output); DG0 (cell output).
  std::shared_ptr<dolfinx::fem::FunctionSpace> W, V, S, Q2, DG0;
  std::shared_ptr<dolfinx::fem::Function<double>> viscosity, yield_stress,
      pipe_velocity;
  std::vector<std::shared_ptr<const dolfinx::fem::DirichletBC<double>>> bcs;
  std::array<std::vector<std::int32_t>, 2> pipe_dofs;       ///< owned, per component
  std::array<std::vector<std::int32_t>, 2> pipe_dofs_local; ///< owned + ghosts
  std::vector<std::int32_t> bc_dofs;                        ///< all Dirichlet dofs (local)
  std::vector<char> is_bc;                                  ///< 1 at those dofs
  std::vector<std::int32_t> velocity_dofs, pressure_dofs;   ///< owned dofs of W
  bool half = false;     ///< half tank (symmetry line)
  double pipe_diameter;  ///< [m]

private:
  /// The entries of W's velocity and pressure for those of V and of the
  /// collapsed pressure space P1 (outputs without collapsing again).
  std::vector<std::int32_t> _velocity_entries, _pressure_entries;
  std::shared_ptr<dolfinx::fem::FunctionSpace> _P1;
  void pin_pressure(bool lid);
  void index_dofs();
};

/// @brief The form constants of the body force, ρ g (Eq. 8), by the names
/// the UFL forms give them ("density", "gravity"); a method adds its own.
std::map<std::string, std::shared_ptr<const dolfinx::fem::Constant<double>>>
body_force_constants(const FlowParameters& parameters);

} // namespace liquepipe
