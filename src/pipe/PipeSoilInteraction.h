// liquepipe — one coupled run: rigid pipe (Eq. 9) in a regularised Bingham
// fluid (Eqs. 1-3, 8) whose yield stress and viscosity follow p' of the
// re-consolidating soil (Eqs. 4-7; SoilModel: the 1D p'(z, t) of Eqs.
// 10-14, the plane u_e on the flow mesh, or none), on a mesh that follows
// the pipe.
#pragma once

#include "meshing/PipeMeshes.h"
#include "ale/MeshMotion.h"
#include "ale/MeshPolicy.h"
#include "flow/FlowSolver.h"
#include "rheology/EnhancedBingham.h"
#include "pipe/PipeMotion.h"
#include "pipe/RigidPipe.h"
#include "pipe/SoilModel.h"
#include "pipe/StepRecord.h"

#include <array>
#include <chrono>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

namespace liquepipe
{

/// How the pipe and the fluid are coupled within a time step.
enum class CouplingScheme
{
  /// Newton on (u, p, U) with the pipe law bordering the flow Jacobian:
  /// stable for any pipe mass, including zero.
  implicit,
  /// The paper's staggered Dirichlet-Neumann fixed point: prescribe U, solve
  /// the flow, update U from Eq. (9); converges only if the pipe's discrete
  /// stiffness M/dt + K dt exceeds the fluid's drag coefficient dF/dU.
  staggered
};

/// @brief Time stepping, coupling, motion and mesh policies of a run, SI units.
struct InteractionParameters
{
  double end_time = 30;           ///< [s]
  double initial_step = 1e-3;     ///< [s]
  double min_step = 1e-6;         ///< [s]; below it the run gives up
  double max_step = 2.0;          ///< [s]
  /// > 0: constant steps of this size, no error control [s]
  double fixed_step = 0;
  /// Local time-discretisation error allowed per step on the pipe
  /// displacement [m] (the step size follows it).
  double displacement_tolerance = 2e-5;
  int time_order = 2;             ///< 1 = backward Euler, 2 = BDF2
  double max_step_growth = 2.0;   ///< per accepted step
  int max_step_failures = 10;     ///< consecutive failed attempts before giving up
  /// The pipe counts as arrested while |v| is below this [m/s].
  double arrest_speed = 1e-6;

  CouplingScheme coupling = CouplingScheme::implicit;
  int staggered_max_iterations = 30;
  double staggered_tolerance = 1e-8; ///< on |dU| relative to max(|U|, arrest_speed)
  double staggered_relaxation = 1.0; ///< 1 = the plain scheme of the paper

  /// Free or prescribed motion of each pipe velocity component.
  PipeMotionParameters pipe_motion;
  /// ALE or fixed mesh, and when to regenerate the mesh.
  MeshPolicyParameters mesh_policy;
  /// Prescribed motion on an ALE mesh: the pipe moves at most this many
  /// pipe-boundary element sizes (pi D/pipe_segments) per step.
  double travel_per_step = 1.0;
  /// Prescribed motion: the stress scale at the pipe, tau_y + eta U/D
  /// (Eqs. 4-7 at the pipe centre's depth, U the prescribed speed), changes
  /// by at most this fraction per step. With the pipe at rest the flow is
  /// hydrostatic and such a step costs no flow solve.
  double rheology_change = 0.05;

  /// Initial pipe state: spring displacement [m] and velocity [m/s].
  std::array<double, 2> initial_displacement = {0, 0};
  std::array<double, 2> initial_velocity = {0, 0};
  /// Extra initial elevation of the pipe that does not load the spring [m]
  /// (the clamp rotation of paper Appendix II).
  double initial_elevation_shift = 0;
  /// Consolidation time at t = 0 [s] (sand already partly re-consolidated).
  double consolidation_start = 0;

  void validate() const;
  std::string describe() const;
};

/// @brief A time step that could not be completed (the message says when
/// and why).
class StepFailure : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

/// @brief The staggered scheme diverged (an instability of the scheme, not
/// of the physics: the message gives the amplification estimate).
class CouplingDivergence : public StepFailure
{
public:
  using StepFailure::StepFailure;
};

/// @brief Everything a coupled run is built from (SI units).
struct PipeSoilParameters
{
  meshing::TankGeometry tank;
  FlowParameters flow;
  /// The base soil's rheology (Eqs. 4-7; a plane model's zones have their own)
  EnhancedBinghamParameters rheology;
  RigidPipeParameters pipe;
  /// The soil model and its parameters (make_soil_model)
  SoilParameters soil;
  MeshMotionParameters motion;
  InteractionParameters interaction;
};

/// @brief The time loop of a coupled run (flotation, dragging, any mix of
/// free and prescribed pipe motion): owns the mesh (regenerated when needed),
/// the flow solver, the mesh motion, the pipe and the soil model.
///
/// One step: choose dt (displacement-error control for free components;
/// travel per step, rheology change and the velocity table's breakpoints for
/// prescribed ones) -> predict the pipe position and move the mesh there, or
/// regenerate it around the pipe (MeshPolicyParameters; the flow state is
/// carried over) -> advance the soil model and fill tau_y, eta at every
/// mesh node from p' where it is now -> solve flow and free pipe
/// velocities (implicit or staggered) -> estimate the time error, accept or
/// retry. The flow is quasi-static (no inertia), so it has no state of its
/// own across steps apart from Newton's initial guess.
class PipeSoilInteraction
{
public:
  /// @throws ConsolidationError if the soil's re-consolidation up to
  /// InteractionParameters::consolidation_start fails;
  /// std::invalid_argument on bad parameters
  PipeSoilInteraction(MPI_Comm comm, const PipeSoilParameters& parameters);
  ~PipeSoilInteraction();

  /// @brief Take one accepted time step. Collective.
  /// @throws StepFailure (or CouplingDivergence) with the reason.
  StepRecord step();

  /// @name Driven steps: the pipe moved from outside
  /// A section of a pipeline (issue 23): the beam chooses the step and the
  /// pipe's velocity; the section answers with the fluid force. One step is
  /// begin_driven_step(), any number of solve_driven() (the beam's coupling
  /// iterations), then accept_driven_step() or abandon_driven_step(). The
  /// time-step control, the pipe law and the spring of step() are not used.
  ///@{
  /// @brief Start a step of size dt [s] with the pipe predicted at
  /// displacement `w_predicted` [m]: the mesh is moved there (or
  /// regenerated, as the mesh policy says), the consolidation advanced and
  /// the rheology filled at t + dt, the flow state kept. Collective.
  /// @throws StepFailure if the mesh would invert
  void begin_driven_step(double dt, const std::array<double, 2>& w_predicted);
  /// @brief The flow over the step with the pipe at `velocity` [m/s]
  /// (steady: no inertia); the fluid force in `force` (reaction, full pipe
  /// [N/m]). Starts from the last solve scaled to the new speed. Collective.
  FlowSolveStats solve_driven(const std::array<double, 2>& velocity, PipeForce& force);
  /// @brief dF_y/dv_y [N s/m^2] at the last solve_driven() (the flow
  /// method's FlowSolver::pipe_force_tangent), or nothing: the method has
  /// none, or the pipe was at rest (no solve). Collective.
  std::optional<double> driven_tangent();
  /// True if the flow method gives tangents (FlowSolver::has_force_tangent).
  bool has_driven_tangent() const { return _flow->has_force_tangent(); }
  /// @brief Accept the step with the pipe at `w` [m], `v` [m/s] at its end
  /// (the force of the last solve_driven()); the mesh follows. Collective.
  StepRecord accept_driven_step(const std::array<double, 2>& w, const std::array<double, 2>& v);
  /// @brief Abandon the step: the flow of the last accepted step back, the
  /// time unchanged (the mesh is moved again by the next begin).
  void abandon_driven_step();
  ///@}

  /// @brief True once end_time is reached.
  bool finished() const { return _t >= _p.end_time * (1 - 1e-12); }

  double time() const { return _t; }
  /// Accepted steps so far.
  int steps() const { return _step; }
  const RigidPipe& pipe() const { return *_pipe; }
  FlowSolver& flow() { return *_flow; }
  /// @brief Set eta, tau_y and p' at the nodes' current depths (the mesh
  /// moved to the accepted pipe position after the solve). Call before
  /// writing fields.
  void prepare_output();
  /// p' on the flow mesh (P1, same space as eta and tau_y) [Pa].
  std::shared_ptr<dolfinx::fem::Function<double>> p_eff_field() { return _p_eff; }
  /// Number of mesh generations so far (1 = the initial mesh).
  int meshes() const { return _meshes; }
  /// Time at which the pipe first stayed below the arrest speed (or < 0).
  double arrest_time() const { return _arrest_time; }
  /// The end of the last step before the arrest (the arrest lies in
  /// [arrest_time_lower(), arrest_time()]); -1 if not arrested.
  double arrest_time_lower() const { return _arrest_time < 0 ? -1.0 : _arrest_lower; }
  /// Upward buoyancy of the full pipe, rho g pi D^2/4 (Archimedes) [N/m].
  std::array<double, 2> buoyancy() const;
  /// The no-soil equilibrium: weight + buoyancy against the spring [m].
  std::array<double, 2> no_soil_equilibrium() const;
  /// Solve the steady flow with the pipe at its current position and a
  /// prescribed velocity; returns the reaction (e.g. the drag coefficient
  /// of the Newtonian test).
  PipeForce steady_force(std::array<double, 2> velocity);
  /// Pipe centre now [m].
  std::array<double, 2> pipe_centre() const;
  const InteractionParameters& parameters() const { return _p; }
  /// Total flow Newton iterations so far.
  long total_newton_iterations() const { return _total_newton; }
  /// The soil model (its steps, summary, outputs).
  SoilModel& soil() { return *_soil; }
  const SoilModel& soil() const { return *_soil; }
  /// @brief The soil model's own tables at the current time
  /// (SoilModel::write_outputs, after SoilModel::open_outputs). Collective.
  void write_soil_outputs() { _soil->write_outputs(_t, *_flow, *_p_eff, _timings); }
  /// Unit vector along which F_drag is measured: the prescribed motion's
  /// direction, or (free motion) that of the net no-soil load W + buoyancy.
  std::array<double, 2> drag_direction() const { return _drag_direction; }
  /// Regenerations whose flow could not be carried over (started from rest).
  int transfer_failures() const { return _transfer_failures; }
  /// Wall time by activity so far.
  const LoopTimings& timings() const { return _timings; }
  /// Pipe-boundary element size pi D / pipe_segments [m].
  double pipe_element_size() const;
  /// True if the mesh moved or was regenerated since the last call.
  bool mesh_changed();

  /// @brief Store everything the next steps depend on, this rank's part:
  /// time and step controller, the pipe and its BDF2 history, the soil
  /// model, where the mesh was generated, the flow state. Also drops
  /// the flow solver's kept factorisation, so that the run continues as a
  /// restart from this state does. Collective.
  void save_state(io::StateArchive& archive);
  /// @brief Continue from a state stored by save_state() of a run of the same
  /// scene on the same number of ranks: the mesh is generated where that
  /// run generated its current one, and moved to the pipe. Collective.
  /// @throws std::runtime_error if the state does not fit.
  void load_state(const io::StateArchive& archive);

private:
  using clock = std::chrono::steady_clock;
  /// A converged attempt of a step (free or driven), as accept() takes it.
  struct Attempt
  {
    double dt = 0;
    RemeshReason remesh = RemeshReason::none; ///< the step's regeneration
    MeshQuality quality;
    StepRecord record; ///< so far: rejected attempts, the remesh jump
    PipeForce force;   ///< the fluid's, of the solve (at rest: buoyancy)
    bool rest = false; ///< the pipe at rest: no flow solve
    double error = 0;  ///< time-error estimate [m]
    int newton = 0;    ///< flow iterations of the accepted solve(s)
    int total_newton = 0; ///< ... including rejected attempts
    int coupling = 0;  ///< staggered iterations (1 implicit; 0 driven)
    clock::time_point start;
  };

  double choose_step(double& target);
  MeshQuality move_mesh_to(const std::array<double, 2>& w_pred, RemeshReason& remesh,
                           StepRecord& rec);
  void guess_flow(const PipeVelocityLaw& law, double dt);
  /// @brief The attempt accepted, the pipe already at the step's end and
  /// the clock to go to `t`: the soil's state committed, the mesh to the
  /// pipe, the record. Shared by step() and accept_driven_step().
  StepRecord accept(Attempt& attempt, double t);
  void record_step(StepRecord& rec, double dt, const PipeForce& F, const MeshQuality& q,
                   bool rest, double err);

  /// At the current pipe position, or at displacement `w` if given.
  void build_mesh(std::optional<std::array<double, 2>> w = std::nullopt);
  /// Regenerate around the current pipe position, carry the flow over and
  /// (optionally) measure the force jump; returns the jump (or NaN).
  double regenerate();
  /// The soil model advanced to t, tau_y and eta on the current node positions.
  void fill_rheology(double t);
  FlowSolveStats solve_staggered(const PipeVelocityLaw& law, int& iterations);
  /// Where the pipe is now, for the soil model.
  PipeLocation pipe_location() const;
  /// The soil model advanced to t + dt changed the stress scale at the pipe
  /// by more than time.rheology_change allows, which its prediction did not
  /// foresee: retry with a smaller step (set here). Prescribed motion only.
  bool rheology_outran_prediction(double dt);
  /// Step limits of prescribed motion (travel, rheology change) from dt.
  double limit_prescribed_step(double dt);
  /// tau_y + eta U/D at the pipe at time t, p' from the soil model [Pa].
  double stress_scale(double t, double speed);
  /// tau_y + eta U/D of the base soil at p' = `p_eff` [Pa].
  double stress_scale_of(double p_eff, double speed) const;
  /// True if the pipe is held at rest over [t, t + dt] (no free component):
  /// the flow is then the hydrostatic rest state, no solve needed.
  bool at_rest(double dt) const;
  /// Land on `target` without a sliver of a step (as for end_time).
  static double land_on(double dt, double remaining, bool adaptive);

  MPI_Comm _comm;
  meshing::TankGeometry _tank;
  FlowParameters _flow_parameters;
  EnhancedBingham _rheology;
  MeshMotionParameters _motion_parameters;
  InteractionParameters _p;
  std::unique_ptr<RigidPipe> _pipe;
  std::unique_ptr<SoilModel> _soil;
  meshing::Domain _domain;
  std::unique_ptr<FlowSolver> _flow;
  std::unique_ptr<MeshMotion> _motion;
  std::shared_ptr<dolfinx::fem::Function<double>> _p_eff;
  std::array<double, 2> _w_mesh = {0, 0}; // pipe displacement at mesh generation
  double _t = 0, _dt;
  int _step = 0, _meshes = 0, _steps_on_mesh = 0;
  double _arrest_time = -1;
  double _arrest_lower = 0;
  long _total_newton = 0;
  std::array<double, 2> _last_force = {0, 0}; // F_fluid of the last accepted step
  std::array<double, 2> _drag_direction = {0, 1};
  LoopTimings _timings;
  bool _mesh_changed = true;
  /// The driven step under way (begin_driven_step .. accept/abandon).
  std::optional<Attempt> _driven;
  /// A regeneration in an attempt of the driven step under way: retried
  /// attempts keep that mesh (at most one per step, as in step()).
  RemeshReason _driven_remesh = RemeshReason::none;
  double _driven_jump = std::numeric_limits<double>::quiet_NaN();
  int _transfer_failures = 0;
};

} // namespace liquepipe
