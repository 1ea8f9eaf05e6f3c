// liquepipe — the flow-solver interface: Stokes flow of a Bingham fluid
// (paper Eqs. 1–3, 8 without inertia) around a rigid pipe, solved by one of
// three nonlinear methods on the same flow problem (FlowProblem):
//   - BinghamStokes: regularised viscosity, Newton with continuation;
//   - AugmentedLagrangian: exact yield stress (ALG2, no regularisation);
//   - InteriorPoint: exact yield stress (primal-dual cone program).
// The drivers (drag, run, the pipe coupling) see only this interface, and
// ask a method's properties of its solver or of the method table.
#pragma once

#include "common/dolfinx_fwd.h"

#include "meshing/PipeMeshes.h"

#include "format/StateArchive.h"

#include <array>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <stdexcept>
#include <vector>

namespace liquepipe
{

/// Nonlinear methods for the Bingham flow.
enum class FlowMethod
{
  regularized_newton,   ///< BinghamStokes: regularised viscosity, Newton
  augmented_lagrangian, ///< AugmentedLagrangian: exact yield (ALG2)
  interior_point        ///< InteriorPoint: exact yield (primal-dual cone program)
};

/// @brief What is known of a method before any solver is made: its names
/// and its kind of yield. One row per FlowMethod (flow_methods()): the scene
/// reader, the start-up listing and the logs take the names from there.
struct FlowMethodTraits
{
  FlowMethod method;
  std::string_view key;        ///< the scene's solver.method value
  std::string_view name;       ///< in the start-up listing
  std::string_view iterations; ///< what its iterations are called in logs
  /// No regularisation: true plugs, and a free pipe is arrested when the
  /// soil holds it rigidly (a regularised pipe creeps: arrested below a speed).
  bool exact_yield;
};

/// The method table, in FlowMethod's order.
std::span<const FlowMethodTraits> flow_methods();

/// The table's row of `method`.
const FlowMethodTraits& flow_method_traits(FlowMethod method);

/// @brief Parameters of the interior-point method (InteriorPoint;
/// dimensionless unless stated).
struct InteriorPointParameters
{
  int max_iterations = 100;
  /// Converged when the complementarity gap sum_q w_q (t_q s_q - d_q.y_q)
  /// is below `tolerance` x the dissipation and the momentum residual has
  /// fallen below `tolerance` of its start (it falls by (1 - alpha) per
  /// iteration). The gap bounds the error of the dissipation (and so of
  /// F U). The round-off of the ill-conditioned tangent (W ~ s/t in the
  /// plugs) stalls it at a floor of the problem's (higher at high Bingham
  /// numbers; the floors measured are in demos/drag/README.md): a tolerance below it stops at the stall
  /// (the next step of no length or not finite) with the last finite
  /// iterate, accepted with a warning where the gap is below 1e-6, a
  /// failure above (never NaN).
  double tolerance = 1e-6;
  /// Fraction of the way to the cones' boundaries that a step may go.
  double step_to_boundary = 0.99;
  /// When a solve starts from the previous one instead of cold (y = 0,
  /// t = |d| + gamma_ref): from the iterate the previous solve kept (see
  /// warm_start_gap), else from its solution, y pushed inside its ball
  /// (|y| <= 0.99 s) and t re-centred at |d| + gamma_ref.
  enum class WarmStart
  {
    /// from a kept iterate always; from a solution for a prescribed pipe
    /// velocity only (re-centred: it pays for a prescribed velocity and costs
    /// for a free pipe, demos/drag/README.md)
    automatic,
    on,
    off
  };
  WarmStart warm_start = WarmStart::automatic;
  /// A solve keeps its iterate at the first iteration whose gap is below
  /// warm_start_gap x the dissipation, still near the central path, and the
  /// next warm start resumes from it (0: not kept). Measured on Towhata
  /// (with one corrector): 204 iterations without, 172 at 1e-2, 174 at
  /// 1e-3, 179 at 3e-4; pipe 3 warm from it 258 against 284 cold.
  double warm_start_gap = 1e-2;
  /// Gondzio's centrality correctors per iteration, each a solve with the
  /// iteration's factors (0: Mehrotra's predictor-corrector alone).
  /// Measured on Towhata: 230 iterations with none, 205, 191, 183 with 1-3
  /// (reach 0.1); with reach 0.5, one: 174 (and the plastic limit 34 -> 24).
  int centrality_correctors = 1;
  /// gamma_ref [1/s] where the pipe speed does not set it (a free pipe, a
  /// pipe at rest): the cold start's t = |d| + gamma_ref and the stress
  /// scale. (The defaults of this and rigid_tolerance are ALG2's, so that
  /// both exact methods call the same pipe held and the same point rigid.)
  double reference_shear_rate = 1e-2;
  /// The solver's resolution of a rigid motion: the pipe is held when |U|
  /// <= rigid_tolerance x reference_shear_rate x D (and every point of the
  /// cells touching it is rigid), and a rigid point's effective viscosity
  /// is taken at the strain rate rigid_tolerance x reference_shear_rate.
  double rigid_tolerance = 1e-3;

  /// @brief Throws std::invalid_argument naming the field.
  void validate() const;
  /// @brief The listing's line of this method.
  std::string describe() const;
};

/// @brief Parameters of the augmented-Lagrangian (ALG2) method
/// (AugmentedLagrangian), SI units.
struct AugmentedLagrangianParameters
{
  /// Augmentation r [Pa s]; 0: r = augmentation_factor (eta + tau_y/gamma_ref)
  /// with the largest eta, tau_y on the mesh and gamma_ref = |U|/D (or
  /// reference_shear_rate for a pipe at rest or free).
  double augmentation = 0;
  double augmentation_factor = 0.3;
  /// gamma_ref where the pipe speed does not set it [1/s].
  double reference_shear_rate = 1e-2;
  int max_iterations = 5000;
  /// Converged when max|gamma_dot(e(u) - d)| <= tolerance gamma_ref, the
  /// pipe force changed by <= force_tolerance (relative) over the last
  /// `window` iterations, and the work balance closes: |dissipation -
  /// (power of the pipe + power of gravity)| <= force_tolerance x the
  /// dissipation (this gap follows the force error, the force change
  /// alone does not). tolerance x reference_shear_rate x D is also the
  /// velocity resolution of a pipe held rigidly.
  double tolerance = 1e-3;
  double force_tolerance = 1e-4;
  int window = 10;
  /// Nesterov extrapolation of (d, multiplier) with restart (Goldstein,
  /// O'Donoghue, Setzer & Baraniuk 2014, fast ADMM).
  bool accelerate = true;

  /// @brief Throws std::invalid_argument naming the field.
  void validate() const;
  /// @brief The listing's line of this method.
  std::string describe() const;
};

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

/// @brief Parameters of the regularised Newton method (BinghamStokes), SI
/// units. The exact-yield methods' drivers use them too where they solve
/// regularised: the meshes of a drag's mesh sequence and its --verify.
struct RegularizedNewtonParameters
{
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
  int max_iterations = 60;   ///< per solve attempt / continuation stage
  /// A continuation stage still taking damped steps after this many
  /// iterations is abandoned for a smaller step.
  int patience = 10;
  /// Converged when max|delta u| <= rtol max|u| and max|delta p| <= rtol max|p|.
  double rtol = 1e-9;
  /// Chord iterations at the end: after a full step with max|delta u| <=
  /// this max|u|, the next increments reuse the last factorisation (no
  /// Jacobian assembly or factorisation) while each is at most
  /// `chord_contraction` times the last; 0 disables. (A chord iteration
  /// costs about 0.15 of a full one here: pipe 3 and Towhata,
  /// demos/drag/README.md "Where a time step's time goes".)
  double chord_switch = 0.1;
  double chord_contraction = 0.3; ///< in (0, 1): the chord's slowest accepted rate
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

  /// Reuse the LU factors of an earlier Jacobian as the preconditioner of
  /// GMRES on the current one, refactoring when that needs many iterations.
  bool reuse_factorization = false;
  int krylov_max_iterations = 30;  ///< GMRES iterations before refactoring
  int krylov_refactor_after = 8;   ///< refactor next time after this many
  double krylov_rtol = 1e-10;      ///< relative tolerance of GMRES

  /// @brief Throws std::invalid_argument naming the field.
  void validate() const;
  /// @brief The listing's lines of this method (formulation to continuation).
  std::string describe() const;
};

/// @brief Parameters of the Bingham flow solver, SI units: the method, the
/// common part (the fluid, the surface, the linear solver) and each
/// method's own.
struct FlowParameters
{
  /// The nonlinear method (scene key solver.method).
  FlowMethod method = FlowMethod::regularized_newton;
  double density = 1876;                      ///< rho [kg/m^3] (18.4 kN/m^3 / g)
  std::array<double, 2> gravity = {0, -9.81}; ///< [m/s^2]
  SurfaceCondition surface = SurfaceCondition::traction_free;
  /// Linear solver: PETSc options prefix "flow_" (e.g. -flow_pc_type);
  /// direct LU with this package by default.
  std::string lu_package = "mumps";

  /// Regularised Newton (method = regularized_newton, and the regularised
  /// solves of the exact methods' drivers).
  RegularizedNewtonParameters newton;
  /// Augmented Lagrangian (method = augmented_lagrangian): exact yield.
  AugmentedLagrangianParameters augmented;
  /// Interior point (method = interior_point): exact yield.
  InteriorPointParameters interior_point;

  /// @brief Throws std::invalid_argument naming the field.
  void validate() const;
  /// @brief Human-readable listing (printed at start-up).
  std::string describe() const;
  /// @brief Whether the method's linear systems are symmetric, so MUMPS
  /// factorises them as L D L^T: the exact Newton Jacobian of the primal
  /// formulation (the Hessian of the regularised dissipation potential),
  /// the interior point's (the cone tangents are symmetric) and ALG2's
  /// Stokes operator. The primal-dual Jacobian and the mixed form keep LU.
  bool symmetric_jacobian() const;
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

/// Statistics of one FlowSolver::solve() or solve_coupled().
struct FlowSolveStats
{
  bool converged = false;
  /// Nonlinear iterations (named by FlowSolver::iteration_name()): Newton
  /// iterations over all stages (regularised Newton; a drag's mesh sequence
  /// adds its levels'), augmented-Lagrangian iterations (one
  /// back-substitution each) or interior-point iterations (one
  /// factorisation each, its Stokes start counted).
  int newton_iterations = 0;
  int stages = 0;              ///< continuation stages (1 = direct; exact yield: 1)
  int rejected_stages = 0;     ///< stages retried with a smaller step
  double final_parameter = 0;  ///< m or epsilon of the returned solution
  double seconds = 0;          ///< wall time
  int factorizations = 0;      ///< numeric LU factorisations
  int krylov_iterations = 0;   ///< GMRES iterations (lagged factorisation)
  std::string message;         ///< why it failed, if it did
  /// Augmented Lagrangian: final strain-rate mismatch max|gamma_dot(e(u) - d)|
  /// relative to the reference shear rate. Interior point: the last
  /// iterate's complementarity gap / dissipation (infinite before the first).
  double mismatch = 0;
  /// Augmented Lagrangian: the augmentation r [Pa s].
  double augmentation = 0;
  /// Augmented Lagrangian: |dissipation - power input| / dissipation at the end.
  double work_gap = 0;
};


/// @brief A Bingham flow problem on one mesh with its solution method.
///
/// Viscosity and yield stress are P1 fields (set them uniformly or node by
/// node, e.g. from p'(z, t) via Eqs. 4–7). Boundary conditions by facet tag
/// (FlowProblem): no-slip on bottom, side walls and outer wall;
/// traction-free free surface (or a rigid lid); u_x = 0 on the symmetry
/// line; rigid velocity (no-slip: rough pipe) on the pipe.
class FlowSolver
{
public:
  virtual ~FlowSolver() = default;

  /// The nonlinear method this solver is.
  virtual FlowMethod method() const = 0;
  /// Its row of the method table (names, kind of yield).
  const FlowMethodTraits& traits() const { return flow_method_traits(method()); }
  /// True for the methods without regularisation (true plugs; a free pipe
  /// is arrested when pipe_rigidly_held(), not below a creeping speed).
  bool exact_yield() const { return traits().exact_yield; }
  /// What its iterations (FlowSolveStats::newton_iterations) are called in
  /// logs: "Newton", "ALG2", "interior-point".
  std::string_view iteration_name() const { return traits().iterations; }
  /// Its name in listings.
  std::string_view name() const { return traits().name; }
  /// @brief Whether pipe_force_tangent() gives tangents (after a converged
  /// solve); without them a caller differentiates the force itself.
  virtual bool has_force_tangent() const { return false; }

  /// @brief Uniform viscosity eta [Pa s] and yield stress tau_y [Pa].
  virtual void set_uniform_rheology(double viscosity, double yield_stress) = 0;
  /// The P1 viscosity field eta(x) [Pa s] (write its values, then solve).
  virtual dolfinx::fem::Function<double>& viscosity() = 0;
  /// The P1 yield stress field tau_y(x) [Pa].
  virtual dolfinx::fem::Function<double>& yield_stress() = 0;

  /// @brief Rigid pipe velocity (U_x, U_y) [m/s] imposed on the pipe boundary.
  virtual void set_pipe_velocity(std::array<double, 2> velocity) = 0;
  /// @brief Target regularisation parameter (m [s] or epsilon [1/s]);
  /// methods without regularisation ignore it.
  virtual void set_regularization_parameter(double value) = 0;

  /// @brief Solve from the current state (warm or cold start).
  virtual FlowSolveStats solve() = 0;
  /// @brief Solve the flow and the pipe velocity together (implicit
  /// coupling with the pipe velocity law). @pre on the half tank only U_y free
  virtual FlowSolveStats solve_coupled(const PipeVelocityLaw& law) = 0;

  /// Pipe velocity (U_x, U_y) of the current state [m/s].
  virtual std::array<double, 2> pipe_velocity() const = 0;
  /// @brief Multiply the velocity field (and the pipe velocity) by `factor`.
  virtual void scale_velocity(double factor) = 0;
  /// @brief Keep a copy of the current state / return to it.
  virtual void checkpoint() = 0;
  virtual void restore_checkpoint() = 0;

  /// @brief Store the state a later solve depends on (the solution as the
  /// next initial guess, continuation and augmentation parameters), this
  /// rank's part, under names starting with `prefix`. A restart that loads it
  /// on the same mesh and partition continues exactly as the run would have.
  virtual void save_state(io::StateArchive& archive, const std::string& prefix) const = 0;
  /// @brief Load a state stored by save_state() on the same mesh; throws
  /// std::runtime_error if it does not fit this mesh.
  virtual void load_state(const io::StateArchive& archive, const std::string& prefix) = 0;
  /// @brief Drop any factorisation kept across solves, so the next solve
  /// factorises afresh, as one after a restart does (called at every
  /// checkpoint: the continued and the uninterrupted run then agree).
  virtual void drop_factorization() = 0;

  /// @brief Force on the pipe from the last solve (collective).
  virtual PipeForce pipe_force() = 0;
  /// @brief The derivative of the fluid force on the pipe with respect to
  /// the prescribed pipe velocity, dF_i/dU_i [N s/m^2] (full pipe), at the
  /// last converged solve (the response to a unit pipe velocity through
  /// the factorised Jacobian: one back-substitution). Collective.
  /// @return nothing for a method without one (has_force_tangent(): the
  /// exact-yield methods, whose force is not differentiable at a plug)
  virtual std::optional<double> pipe_force_tangent(int /*component*/) { return std::nullopt; }
  /// @brief Viscous + plastic dissipation rate [W/m], full pipe domain.
  virtual double dissipation() = 0;

  /// @brief Forget the solution (next solve is a cold start).
  virtual void reset() = 0;
  /// @brief u = 0, hydrostatic pressure (exact at rest for any rheology).
  /// @pre gravity vertical; pipe velocity 0
  virtual void set_rest_state(double surface_elevation) = 0;
  /// True once a solve converged (or a state was carried over).
  virtual bool has_solution() const = 0;
  /// @brief True if the last solution holds the pipe rigidly: no yielded
  /// point in the cells touching it and |U| within the solver's velocity
  /// resolution. Only exact-yield methods can say so (regularised: false).
  virtual bool pipe_rigidly_held() const { return false; }
  /// @brief Initial guess from a solver of the same method on another mesh
  /// of the same domain (collective); one that guesses_from_other_methods()
  /// also takes another method's flow, the others throw
  /// std::invalid_argument for it.
  virtual void initial_guess_from(const FlowSolver& other) = 0;
  /// Whether initial_guess_from() takes another method's flow.
  virtual bool guesses_from_other_methods() const { return false; }

  /// @brief A posteriori error indicator per owned cell, eta_K^2 [W/m]: each
  /// cell's share of the error in the dissipation rate (the adaptive meshes'
  /// size map). Collective.
  /// @throws std::logic_error for a method without one (exact yield)
  virtual std::vector<double> cell_error_indicator()
  {
    throw std::logic_error("this flow method has no error indicator (adaptive meshes use "
                           "the regularised solver)");
  }

  /// The velocity of the current state (P2 vector, a copy) [m/s].
  virtual std::shared_ptr<const dolfinx::fem::Function<double>> velocity_field() const = 0;

  /// @brief Output fields of the current state (collective): velocity (P2),
  /// pressure (P2), cell fields shear_rate, effective_viscosity, yielded,
  /// and the rheology eta, tau_y.
  virtual std::vector<std::shared_ptr<const dolfinx::fem::Function<double>>>
  output_fields() = 0;

  /// Number of global unknowns.
  virtual std::int64_t num_dofs() const = 0;
  /// The mesh.
  virtual std::shared_ptr<dolfinx::mesh::Mesh> mesh() const = 0;
  /// The parameters.
  virtual const FlowParameters& parameters() const = 0;
  /// True if the domain is the half tank (forces are doubled to the full pipe).
  virtual bool half_domain() const = 0;

protected:
  /// @brief The error of initial_guess_from() given the solver of another
  /// method by one that takes none (naming both).
  std::invalid_argument guess_from_other_method(const FlowSolver& other) const;
};

/// @brief Check a pipe velocity law before a coupled solve: on the half tank
/// only U_y may be free; a free component needs stiffness >= 0 and a finite
/// load. @throws std::invalid_argument saying which
void check_velocity_law(const PipeVelocityLaw& law, bool half_domain);

/// @brief Archimedes: the hydrostatic force on a full pipe of `diameter` [m]
/// in a fluid of `density` [kg/m^3] under `gravity` [m/s^2], -rho (pi D^2/4) g
/// [N/m]; the force of a fluid at rest, and so the buoyancy that drag
/// forces are measured from.
std::array<double, 2> hydrostatic_force(double density, double diameter,
                                        std::array<double, 2> gravity);

/// @brief The solver of `parameters.method` on `domain`.
std::unique_ptr<FlowSolver> make_flow_solver(const meshing::Domain& domain,
                                             const FlowParameters& parameters);

} // namespace liquepipe
