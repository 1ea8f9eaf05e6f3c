// liquepipe — Bingham flow round a rigid pipe in a box of soil, in 3D
// (issue 38): what every 3D flow method shares (the boundary conditions,
// the rheology fields, the pipe's force as a reaction, on the whole pipe
// and on slices), and the methods' parameters. One class per method
// derives from BoxFlow: BinghamStokes3D (regularised, Newton) and
// AugmentedLagrangian3D (exact yield, ALG2).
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
  /// regularized_newton (BinghamStokes3D) or augmented_lagrangian
  /// (AugmentedLagrangian3D); the interior point is not available in 3D.
  FlowMethod method = FlowMethod::regularized_newton;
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
  /// ALG2's parameters (the 2D method's, with the same meaning).
  AugmentedLagrangianParameters augmented;
  /// The linear solver (PETSc prefix "flow3d_").
  LinearSolverParameters linear;
  /// A solve after a converged one starts from that solution (a time
  /// step's rheology and velocity change little); Newton retries from rest
  /// if that fails.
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
  /// Newton iterations, or ALG2 iterations (one Stokes solve each).
  int newton_iterations = 0;
  int stages = 0;
  bool warm = false; ///< converged from the previous solution (no continuation)
  std::int64_t krylov_iterations = 0; ///< summed over the linear solves
};

/// The force of the fluid on a slice z0 <= z < z1 of the pipe [N] (the
/// velocity dofs of the pipe's surface in the slice; the slices' forces add
/// up to the total exactly).
struct ForceSlice
{
  double z0, z1;
  std::array<double, 2> force;
};

/// @brief Bingham flow round a rigid pipe in a box: the part every method
/// shares.
///
/// Boundary conditions: no slip on the bottom and side walls, the end walls
/// as `end_walls`, a traction-free soil surface (or a rigid lid), the
/// pipe's velocity (U_x, U_y, 0) on its surface and end faces, u_z = 0 on
/// the mid-length symmetry plane and u_x = 0 on the vertical one.
class BoxFlow
{
public:
  virtual ~BoxFlow();
  BoxFlow(const BoxFlow&) = delete;
  BoxFlow& operator=(const BoxFlow&) = delete;

  /// @brief Uniform viscosity eta [Pa s] and yield stress tau_y [Pa].
  void set_uniform_rheology(double viscosity, double yield_stress);
  /// @brief eta and tau_y at the P1 nodes from a function of the point
  /// (e.g. of the depth, from the column re-consolidation).
  void set_rheology(const std::function<std::array<double, 2>(double, double, double)>& rheology);
  /// @brief The pipe's velocity (U_x, U_y) [m/s].
  void set_pipe_velocity(std::array<double, 2> velocity);

  /// @brief Solve (collective); throws std::runtime_error if the method
  /// fails after its retries. A failed iterative linear solve is retried
  /// with the direct method, which the flow then keeps.
  virtual Flow3DStats solve() = 0;

  /// @brief The force of the fluid on the whole pipe [N] (the modelled part
  /// times the mirrored ones), from the reaction.
  std::array<double, 2> pipe_force() const;
  /// @brief The force on `slices` equal slices of the modelled pipe.
  std::vector<ForceSlice> force_profile(int slices) const;
  /// @brief Dissipation rate of the modelled part [W].
  virtual double dissipation() const = 0;
  /// Krylov iterations of all linear solves so far (1 per direct solve),
  /// failed solves included.
  std::int64_t krylov_iterations() const { return _linear->total_iterations(); }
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
  /// The parameters (with the linear method in use).
  const Flow3DParameters& parameters() const { return _p; }

protected:
  /// @pre a pipe spanning the box needs end_walls = slip
  BoxFlow(const meshing::BoxDomain& domain, const Flow3DParameters& parameters);
  /// Called by the method's constructor with its spaces: the fields and
  /// the boundary conditions.
  void set_spaces(std::shared_ptr<const dolfinx::fem::FunctionSpace> W,
                  std::shared_ptr<const dolfinx::fem::FunctionSpace> S);
  /// p = 0 at one dof of the rigid lid (the direct method's datum).
  void pin_pressure();
  /// The force of the fluid on the modelled pipe's `dofs` [N], from _reaction.
  std::array<double, 2> reaction_on(const std::vector<std::array<std::int32_t, 2>>& dofs) const;
  /// The linear solver again, direct, after an iterative one failed.
  void switch_to_direct();
  /// @brief b = F(w) with the Dirichlet rows set to w - g (the Newton
  /// residual of the boundary conditions, lifted through J): the solve
  /// J dw = b gives the step w - dw. Returns its 2-norm (owned rows).
  double assemble_residual(const std::shared_ptr<const dolfinx::fem::Form<double>>& F,
                           const std::shared_ptr<const dolfinx::fem::Form<double>>& J,
                           dolfinx::fem::Function<double>& b) const;
  /// Max |x_i| over the local indices `at`, over all ranks.
  double max_abs(std::span<const double> x, const std::vector<std::int32_t>& at) const;
  /// Sum over all ranks.
  double sum_all(double local) const;

  meshing::BoxDomain _domain;
  Flow3DParameters _p;
  std::shared_ptr<const dolfinx::fem::FunctionSpace> _W, _S;
  std::shared_ptr<dolfinx::fem::Function<double>> _w, _dw, _rigid_mode, _viscosity, _yield_stress;
  std::array<std::shared_ptr<dolfinx::fem::Constant<double>>, 2> _pipe_velocity;
  std::shared_ptr<const dolfinx::fem::Form<double>> _reaction;
  std::vector<std::shared_ptr<const dolfinx::fem::DirichletBC<double>>> _bcs;
  /// The pipe's velocity dofs (W index, component) and their z.
  std::vector<std::array<std::int32_t, 2>> _pipe_dofs;
  std::vector<double> _pipe_dof_z;
  std::vector<std::int32_t> _velocity_owned, _pressure_owned; ///< local W indices
  std::unique_ptr<SaddlePointSolver> _linear;
  bool _pressure_up_to_constant = false;

private:
  void create_bcs();
};

/// Assemble a bilinear form with identity rows and columns at the
/// Dirichlet dofs into A (its sparsity kept between calls), marked symmetric.
void assemble_symmetric(dolfinx::la::petsc::Matrix& A, const dolfinx::fem::Form<double>& a,
                        const std::vector<std::shared_ptr<const dolfinx::fem::DirichletBC<double>>>& bcs);

/// @brief The flow of `parameters.method` (BinghamStokes3D or
/// AugmentedLagrangian3D); throws std::invalid_argument for the interior
/// point.
std::unique_ptr<BoxFlow> make_box_flow(const meshing::BoxDomain& domain,
                                       const Flow3DParameters& parameters);

} // namespace liquepipe
