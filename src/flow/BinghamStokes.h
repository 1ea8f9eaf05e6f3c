// liquepipe — regularised Bingham Stokes flow around a rigid pipe (paper
// Eqs. 1–3, 8 without inertia), Taylor–Hood P2/P1, Newton with continuation.
#pragma once

#include "../common/dolfinx_fwd.h"

#include "../../meshing/PipeMeshes.h"

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <mpi.h>
#include <petscksp.h>


namespace liquepipe
{
class NewtonSystem;

/// Regularisations of the singular tau_y/gamma_dot term of Eq. (3).
enum class Regularization
{
  papanastasiou, ///< tau_y (1 - exp(-m gamma_dot))/gamma_dot, parameter m [s]
  simple,        ///< tau_y/(gamma_dot + epsilon), parameter epsilon [1/s]
  sqrt           ///< tau_y/sqrt(gamma_dot^2 + epsilon^2), parameter epsilon [1/s]
};

/// Discrete formulations of the same regularised problem.
enum class Formulation
{
  primal, ///< velocity-pressure; Newton on the regularised viscosity
  mixed   ///< velocity-pressure-plastic stress (Aposporidis et al. 2011)
};

/// The condition on the tank's top surface (facet tag free_surface).
enum class SurfaceCondition
{
  /// sigma n = 0 on the surface as meshed: fluid may cross it (the surface
  /// would rise or fall; its elevation change is not modelled).
  traction_free,
  /// u_y = 0, no shear stress: a flat surface held by gravity. Accurate
  /// when gravity flattens surface bulges much faster than the flow raises
  /// them (rho g h >> the flow's stresses for bulges h << the depth).
  rigid_lid
};

/// Linearisations of the regularised problem in Newton's method.
enum class Linearization
{
  newton,      ///< the exact Jacobian of the primal residual
  primal_dual, ///< Chan-Golub-Mulet: the plastic stress direction from a carried dual
  /// primal-dual on a state carried over from another mesh (mesh sequences,
  /// adaptive cycles), exact Newton otherwise (from rest it converges in
  /// fewer iterations: demos/drag/README.md)
  automatic
};

/// @brief Parameters of the Bingham flow solver, SI units.
struct FlowParameters
{
  double density = 1876;                      ///< rho [kg/m^3] (18.4 kN/m^3 / g)
  std::array<double, 2> gravity = {0, -9.81}; ///< [m/s^2]
  SurfaceCondition surface = SurfaceCondition::traction_free;
  Regularization regularization = Regularization::papanastasiou;
  /// Target sharpness: m [s] (Papanastasiou) or epsilon [1/s] (simple, sqrt).
  double regularization_parameter = 1e3;
  Formulation formulation = Formulation::primal;
  /// Newton's linearisation (primal formulation, uncoupled solves).
  Linearization linearization = Linearization::newton;
  /// Primal-dual: switch to the exact Jacobian after a full step with
  /// max|delta u| <= this max|u|.
  double primal_dual_switch = 1e-2;
  /// gamma_dot floor keeping the exact-rest state differentiable [1/s].
  double strain_rate_floor = 1e-12;

  // Newton (per solve)
  int newton_max_iterations = 60;   ///< per solve attempt / continuation stage
  /// A continuation stage still taking damped steps after this many
  /// iterations is abandoned for a smaller step.
  int newton_patience = 10;
  /// Converged when max|delta u| <= rtol max|u| and max|delta p| <= rtol max|p|.
  double newton_rtol = 1e-9;
  /// Looser tolerance of the intermediate continuation stages.
  double stage_rtol = 1e-3;
  bool line_search = true;          ///< backtracking on the residual norm

  // Continuation in the regularisation (sharpness s = m or 1/epsilon)
  bool continuation = true;
  /// Try damped Newton at the target before any continuation.
  bool direct_first = true;
  /// Sharpness of the first stage as s0 * gamma_ref (gamma_ref = |U|/D, the
  /// nominal shear rate): 0.01 means m gamma_ref = 0.01 (almost Newtonian).
  double continuation_start = 0.01;
  double continuation_factor = 3; ///< first ratio between stages
  double continuation_max_factor = 10;
  int continuation_max_stages = 60;

  /// Linear solver: PETSc options prefix "flow_" (e.g. -flow_pc_type);
  /// direct LU with this package by default.
  std::string lu_package = "mumps";
  /// Reuse the LU factors of an earlier Jacobian as the preconditioner of
  /// GMRES on the current one, refactoring when that needs many iterations.
  bool reuse_factorization = false;
  int krylov_max_iterations = 30;  ///< GMRES iterations before refactoring
  int krylov_refactor_after = 8;   ///< refactor next time after this many
  double krylov_rtol = 1e-10;      ///< relative tolerance of GMRES

  /// @brief Throws std::invalid_argument naming the field.
  void validate() const;
  /// @brief Human-readable listing (printed at start-up).
  std::string describe() const;
};

/// Force on the pipe by the fluid, per unit length, full pipe [N/m].
struct PipeForce
{
  /// Variationally consistent: minus the residual tested with a rigid
  /// translation of the pipe boundary (the more accurate, used downstream).
  std::array<double, 2> reaction = {0, 0};
  /// Integral of -sigma n over the pipe boundary.
  std::array<double, 2> traction = {0, 0};
};

/// @brief A linear law for the rigid pipe velocity U, solved together with
/// the flow (BinghamStokes::solve_coupled): for each free component i,
///     stiffness_i U_i - F_fluid_i(u, p) = load_i      [N/m],
/// with F_fluid the reaction force of the fluid on the (full) pipe. This is
/// the time-discrete Eq. (9): e.g. backward Euler with mass M, spring K and
/// weight W_i gives stiffness = M/dt + K dt and
/// load = M U^n/dt + W_i - K w^n. A component that is not free keeps the
/// velocity set by set_pipe_velocity().
struct PipeVelocityLaw
{
  std::array<bool, 2> free = {false, false};
  std::array<double, 2> stiffness = {0, 0}; ///< [N s/m^2], >= 0
  std::array<double, 2> load = {0, 0};      ///< [N/m]
};

/// Statistics of one BinghamStokes::solve().
struct FlowSolveStats
{
  bool converged = false;
  int newton_iterations = 0;   ///< total over all stages
  int stages = 0;              ///< continuation stages (1 = direct)
  int rejected_stages = 0;     ///< stages retried with a smaller step
  double final_parameter = 0;  ///< m or epsilon of the returned solution
  double seconds = 0;          ///< wall time
  int factorizations = 0;      ///< numeric LU factorisations
  int krylov_iterations = 0;   ///< GMRES iterations (lagged factorisation)
  std::string message;         ///< why it failed, if it did
};

/// @brief Steady Stokes flow of a regularised Bingham fluid around a rigid
/// pipe moving with a prescribed velocity.
///
/// Viscosity and yield stress are P1 fields (set them uniformly or node by
/// node, e.g. from p'(z, t) via Eqs. 4–7). Boundary conditions by facet tag:
/// no-slip on bottom, side walls and outer wall; traction-free free surface;
/// u_x = 0 on the symmetry line; rigid velocity (no-slip: rough pipe) on the
/// pipe. Without a free surface the pressure is fixed to 0 at one point.
/// The Jacobian's sparsity and the LU factorisation's symbolic analysis are
/// reused across Newton iterations and solves.
class BinghamStokes
{
public:
  /// @brief Spaces, forms, boundary conditions and solver on `domain`.
  /// @pre domain.mesh has P2 (curved) geometry
  BinghamStokes(const meshing::Domain& domain, const FlowParameters& parameters);
  ~BinghamStokes();
  BinghamStokes(const BinghamStokes&) = delete;
  BinghamStokes& operator=(const BinghamStokes&) = delete;

  /// @brief Uniform viscosity eta [Pa s] and yield stress tau_y [Pa].
  void set_uniform_rheology(double viscosity, double yield_stress);

  /// The P1 viscosity field eta(x) [Pa s] (write its values, then solve).
  dolfinx::fem::Function<double>& viscosity() { return *_viscosity; }
  /// The P1 yield stress field tau_y(x) [Pa].
  dolfinx::fem::Function<double>& yield_stress() { return *_yield_stress; }

  /// @brief Rigid pipe velocity (U_x, U_y) [m/s] imposed on the pipe boundary.
  void set_pipe_velocity(std::array<double, 2> velocity);

  /// @brief Target regularisation parameter (m [s] or epsilon [1/s]).
  void set_regularization_parameter(double value);

  /// @brief Solve from the current state (warm or cold start): damped
  /// Newton at the target regularisation; if that fails, continuation in the
  /// regularisation (if enabled) from the last good state.
  FlowSolveStats solve();

  /// @brief Solve the flow and the pipe velocity together: Newton on
  /// (u, p, U) with the pipe velocity law bordering the flow Jacobian (one
  /// LU factorisation and two back-substitutions per iteration per free
  /// component), so the coupling is implicit and stable for any pipe mass,
  /// including zero. Same fallback (continuation) as solve().
  /// @pre primal formulation; on the half tank only U_y may be free.
  FlowSolveStats solve_coupled(const PipeVelocityLaw& law);

  /// Pipe velocity (U_x, U_y) of the current state [m/s].
  std::array<double, 2> pipe_velocity() const { return _U; }

  /// @brief Multiply the velocity field (and the pipe velocity) by `factor`:
  /// an initial guess for a new pipe velocity when the flow pattern changes
  /// slowly (Stokes flow is linear in the velocity for a Newtonian fluid).
  void scale_velocity(double factor);

  /// @brief Keep a copy of the current state (flow and pipe velocity).
  void checkpoint();
  /// @brief Return to the last checkpoint().
  void restore_checkpoint();

  /// @brief Force on the pipe from the last solve (collective).
  PipeForce pipe_force();

  /// @brief Viscous + plastic dissipation rate [W/m], full pipe domain.
  double dissipation();

  /// @brief Forget the solution (next solve is a cold start).
  void reset();

  /// @brief Set the state of a fluid at rest around a pipe at rest: u = 0
  /// and the hydrostatic pressure p = rho g (surface_elevation - y), the
  /// exact solution of Eqs. (1)-(3), (8) for any yield stress and viscosity.
  /// The discrete solution differs by O(h^3) on curved cells (the P1
  /// pressure is linear in the reference cell, not in x), so this is an
  /// initial guess; the force at rest is Archimedes' buoyancy.
  /// @pre gravity vertical; pipe velocity 0; the surface at y = surface_elevation
  void set_rest_state(double surface_elevation);

  /// True once a solve converged (or a state was carried over) and the
  /// state was not reset since.
  bool has_solution() const { return _has_solution; }

  /// @brief Initial guess from the state of a solver on another mesh of the
  /// same domain (a regenerated mesh): u and p evaluated at this mesh's dof
  /// coordinates (StateTransfer), pipe velocity and regularisation copied.
  /// Collective. @pre same formulation
  void initial_guess_from(const BinghamStokes& other);

  /// @brief A posteriori error indicator per owned cell, eta_K^2 [W/m]:
  /// the energy-weighted gap between the discrete deviatoric stress and its
  /// continuous recovery (forms/bingham_stokes.py), an estimate of each
  /// cell's share of the error in the dissipation rate F_drag U. Collective.
  /// @pre primal formulation
  std::vector<double> cell_error_indicator();

  /// @brief Output fields of the current state (collective): velocity (P2),
  /// pressure (P2 interpolation of P1, matching the geometry for XDMF),
  /// and cell fields shear rate, effective viscosity, yielded indicator.
  std::vector<std::shared_ptr<const dolfinx::fem::Function<double>>>
  output_fields();

  /// Number of global unknowns.
  std::int64_t num_dofs() const;
  /// The mesh.
  std::shared_ptr<dolfinx::mesh::Mesh> mesh() const { return _mesh; }
  /// The parameters.
  const FlowParameters& parameters() const { return _p; }
  /// True if the domain is the half tank (forces are doubled to the full pipe).
  bool half_domain() const { return _half; }

private:
  /// Newton at the current constants; returns iterations, or minus the
  /// iterations spent on failure.
  int newton(double rtol, std::string& why, int patience);
  void set_sharpness(double s);
  double sharpness_of(double parameter) const;
  double parameter_of(double sharpness) const;

  FlowParameters _p;
  MPI_Comm _comm;
  std::shared_ptr<dolfinx::mesh::Mesh> _mesh;
  std::shared_ptr<dolfinx::mesh::MeshTags<std::int32_t>> _facet_tags;
  std::shared_ptr<dolfinx::fem::FunctionSpace> _W, _S, _V, _Q2, _DG0;
  std::shared_ptr<dolfinx::fem::Function<double>> _w, _w_saved, _dw,
      _viscosity, _yield_stress, _pipe_velocity;
  std::shared_ptr<dolfinx::fem::Constant<double>> _m, _epsilon;
  std::shared_ptr<dolfinx::fem::Form<double>> _F, _J, _traction_x,
      _traction_y, _dissipation;
  // Error indicator: stress recovery (lumped L2 projection onto P1 tensors)
  std::shared_ptr<dolfinx::fem::Form<double>> _recovery_numerator,
      _recovery_mass, _error_indicator;
  std::shared_ptr<dolfinx::fem::Function<double>> _recovered;
  // Primal-dual Newton: the carried dual L~ (DG1 tensor), its full-step
  // update, and the Jacobian linearised around it.
  std::shared_ptr<dolfinx::fem::Form<double>> _J_primal_dual;
  std::shared_ptr<dolfinx::fem::Function<double>> _dual, _dual_next;
  std::shared_ptr<dolfinx::fem::Expression<double>> _dual_step, _dual_consistent;
  bool _transferred = false; // the state came from another mesh
  /// Scale every node's dual to |L~| = sqrt(L~:L~/2) <= 1.
  void project_dual();
  std::vector<std::shared_ptr<dolfinx::fem::Expression<double>>> _cell_exprs;
  std::vector<std::shared_ptr<const dolfinx::fem::DirichletBC<double>>> _bcs;
  std::array<std::vector<std::int32_t>, 2> _pipe_dofs; // owned, per component
  std::vector<std::int32_t> _velocity_dofs, _pressure_dofs,
      _stress_dofs; // owned dofs of W per block
  std::shared_ptr<dolfinx::fem::FunctionSpace> _L; // collapsed plastic stress
  std::vector<std::int32_t> _L_map;                // L dofs -> W dofs
  std::shared_ptr<dolfinx::fem::Expression<double>> _stress_of_velocity;
  void initialize_plastic_stress();
  /// Newton update of the bordered (flow + pipe velocity) system; returns
  /// the pipe-velocity increments (x <- x - dx, U <- U - dU).
  /// (empty if a linear solve failed).
  std::optional<std::array<double, 2>>
  bordered_increment(const std::array<double, 2>& R);
  /// Reaction force of the current residual (full pipe) [N/m].
  std::array<double, 2> reaction_of_residual();
  std::optional<PipeVelocityLaw> _law;
  std::shared_ptr<dolfinx::fem::Function<double>> _rigid_mode, _checkpoint_w;
  std::array<double, 2> _checkpoint_U = {0, 0};
  bool _checkpoint_has_solution = false;
  std::shared_ptr<dolfinx::fem::Form<double>> _rigid_column, _rigid_row;
  std::array<std::vector<std::int32_t>, 2> _pipe_dofs_local; // owned + ghosts
  std::vector<std::int32_t> _bc_dofs;                        // all Dirichlet dofs (local)
  std::vector<char> _is_bc;                                  // 1 at those dofs
  // per free component: J g_i, J^T g_i and J_bc^{-1} (J g_i)
  std::array<std::shared_ptr<dolfinx::fem::Function<double>>, 2> _column, _row,
      _column_solution;
  std::unique_ptr<NewtonSystem> _system;
  KSP _ksp = nullptr; // owned by _system
  bool _half = false;
  bool _factorized = false;
  int _last_krylov_iterations = 0, _krylov_iterations = 0, _factorizations = 0;
  bool _has_solution = false;
  double _pipe_diameter;
  std::array<double, 2> _U = {0, 0};
  double _target;   // target regularisation parameter
  double _current;  // parameter of the stored solution
};

} // namespace liquepipe
