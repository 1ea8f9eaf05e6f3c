// liquepipe — regularised Bingham Stokes flow round a rigid pipe in a box
// of soil, in 3D (forms/bingham_stokes3d.py; issue 38): the 3D twin of
// BinghamStokes for a pipe of finite length, or spanning the box, moving in
// its cross-section plane.
#pragma once

#include "common/dolfinx_fwd.h"
#include "flow/FlowSolver.h"
#include "flow/SaddlePointSolver.h"
#include "meshing/PipeBox.h"

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace liquepipe
{

/// What the box's end walls (z = 0, z = length) hold.
enum class EndWalls
{
  no_slip, ///< u = 0 (a rigid container wall)
  slip     ///< u_z = 0, no shear (a frictionless wall, or a symmetry plane)
};

/// @brief Parameters of the 3D flow, SI units, with their defaults.
struct Flow3DParameters
{
  double density = 1876;                         ///< rho [kg/m^3]
  std::array<double, 3> gravity = {0, -9.81, 0}; ///< [m/s^2]
  /// Papanastasiou's m [s] at the target (0: the Newtonian fluid eta).
  double regularization_parameter = 1e3;
  double strain_rate_floor = 1e-12; ///< [1/s], keeps rest differentiable
  EndWalls end_walls = EndWalls::no_slip;
  /// The soil surface y = height: traction-free, or a rigid lid (u_y = 0,
  /// shear-free; the pressure then has no datum and is pinned at one point
  /// of the surface, or left to the Krylov method's null space).
  SurfaceCondition surface = SurfaceCondition::traction_free;
  int max_iterations = 60; ///< Newton iterations per continuation stage
  /// Converged when max|delta u| <= rtol max|u| and max|delta p| <= rtol max|p|.
  double rtol = 1e-9;
  double stage_rtol = 1e-3; ///< the same for the intermediate stages
  /// Continuation in m: the first stage at m gamma_ref = continuation_start
  /// (gamma_ref = |U| / D), then m grows by continuation_factor per stage.
  double continuation_start = 0.01;
  double continuation_factor = 10;
  /// The linear solver of each Newton step (PETSc prefix "flow3d_").
  LinearSolverParameters linear;
  /// A solve after a converged one starts from that solution at the target
  /// m (a time step's rheology and velocity change little); if Newton fails
  /// from there, the solve is retried from rest with the full continuation.
  bool warm_start = true;

  /// @brief Throws std::invalid_argument naming the field, value and range.
  void validate() const;
  /// @brief The start-up listing.
  std::string describe() const;
};

/// Statistics of one solve.
struct Flow3DStats
{
  bool converged = false;
  int newton_iterations = 0;
  int stages = 0;
  bool warm = false; ///< converged from the previous solution (no continuation)
  std::int64_t krylov_iterations = 0; ///< summed over the Newton steps
};

/// The force of the fluid on a slice z0 <= z < z1 of the pipe [N] (the
/// velocity dofs of the pipe's surface in the slice; the slices' forces add
/// up to the total exactly).
struct ForceSlice
{
  double z0, z1;
  std::array<double, 2> force;
};

/// @brief Bingham flow round a rigid pipe in a box (Newton on the
/// regularised primal form with continuation in m).
///
/// Boundary conditions: no slip on the bottom and side walls, the end walls
/// as `end_walls`, a traction-free soil surface, the pipe's velocity (U_x,
/// U_y, 0) on its surface and end faces, u_z = 0 on the mid-length
/// symmetry plane and u_x = 0 on the vertical one.
class BinghamStokes3D
{
public:
  /// @param[in] domain the box (meshing::build_box)
  /// @param[in] parameters validated here
  /// @pre a pipe spanning the box needs end_walls = slip (a pipe sliding
  /// through a no-slip wall is refused)
  BinghamStokes3D(const meshing::BoxDomain& domain, const Flow3DParameters& parameters);
  ~BinghamStokes3D();

  /// @brief Uniform viscosity eta [Pa s] and yield stress tau_y [Pa].
  void set_uniform_rheology(double viscosity, double yield_stress);
  /// @brief eta and tau_y at the P1 nodes from a function of the point
  /// (e.g. of the depth, from the column re-consolidation).
  void set_rheology(const std::function<std::array<double, 2>(double, double, double)>& rheology);
  /// @brief The pipe's velocity (U_x, U_y) [m/s].
  void set_pipe_velocity(std::array<double, 2> velocity);

  /// @brief Solve (collective); throws std::runtime_error if Newton fails
  /// at a stage after its retries. A failed iterative linear solve is
  /// retried with the direct method, which the flow then keeps.
  Flow3DStats solve();

  /// @brief The force of the fluid on the whole pipe [N] (the modelled part
  /// times the mirrored ones), from the reaction.
  std::array<double, 2> pipe_force() const;
  /// @brief The force on `slices` equal slices of the modelled pipe.
  std::vector<ForceSlice> force_profile(int slices) const;
  /// @brief Dissipation rate of the modelled part [W].
  double dissipation() const;
  /// Unknowns (velocity and pressure, global).
  std::int64_t num_dofs() const;
  /// The solution (u, p).
  std::shared_ptr<const dolfinx::fem::Function<double>> solution() const;
  /// The factor from the modelled part to the whole pipe (2 per symmetry plane).
  double mirror_factor() const;
  /// eta [Pa s] and tau_y [Pa] at the P1 nodes (as set).
  const dolfinx::fem::Function<double>& viscosity() const { return *_viscosity; }
  const dolfinx::fem::Function<double>& yield_stress() const { return *_yield_stress; }
  /// The box.
  const meshing::BoxDomain& domain() const { return _domain; }

private:
  void create_bcs();
  void pin_pressure();
  Flow3DStats solve_continuation();
  double newton_stage(double m, double rtol, Flow3DStats& stats);
  std::array<double, 2> reaction_on(const std::vector<std::array<std::int32_t, 2>>& dofs) const;

  meshing::BoxDomain _domain;
  Flow3DParameters _p;
  std::shared_ptr<const dolfinx::fem::FunctionSpace> _W, _S;
  std::shared_ptr<dolfinx::fem::Function<double>> _w, _dw, _rigid_mode, _viscosity, _yield_stress;
  std::shared_ptr<dolfinx::fem::Constant<double>> _m;
  std::array<std::shared_ptr<dolfinx::fem::Constant<double>>, 2> _pipe_velocity;
  std::shared_ptr<const dolfinx::fem::Form<double>> _F, _J, _J_precond, _reaction, _dissipation;
  std::vector<std::shared_ptr<const dolfinx::fem::DirichletBC<double>>> _bcs;
  /// The pipe's velocity dofs (W index, component) and their z.
  std::vector<std::array<std::int32_t, 2>> _pipe_dofs;
  std::vector<double> _pipe_dof_z;
  std::vector<std::int32_t> _velocity_owned, _pressure_owned; ///< local W indices
  std::unique_ptr<SaddlePointSolver> _linear;
  std::unique_ptr<dolfinx::la::petsc::Matrix> _A, _P;
  bool _pressure_up_to_constant = false;
  bool _solved = false;            ///< the last solve converged (warm start)
  double _reference_residual = 0; ///< first residual of solve() (the linear atol's scale)
};

} // namespace liquepipe
