// liquepipe — regularised Bingham Stokes flow around a rigid pipe (paper
// Eqs. 1–3, 8 without inertia), Taylor–Hood P2/P1, Newton with continuation.
#pragma once

#include "flow/FlowProblem.h"
#include "flow/FlowSolver.h"

#include <array>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <mpi.h>
#include <petscksp.h>


namespace liquepipe
{
class NewtonSystem;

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
class BinghamStokes : public FlowSolver
{
public:
  /// @brief Spaces, forms, boundary conditions and solver on `domain`.
  /// @pre domain.mesh has P2 (curved) geometry
  BinghamStokes(const meshing::Domain& domain, const FlowParameters& parameters);
  ~BinghamStokes() override;
  BinghamStokes(const BinghamStokes&) = delete;
  BinghamStokes& operator=(const BinghamStokes&) = delete;

  FlowMethod method() const override { return FlowMethod::regularized_newton; }
  /// The primal formulation's (the mixed one has no bordered solve).
  bool has_force_tangent() const override
  {
    return _p.newton.formulation == Formulation::primal;
  }

  /// @brief Uniform viscosity eta [Pa s] and yield stress tau_y [Pa].
  void set_uniform_rheology(double viscosity, double yield_stress) override;

  /// The P1 viscosity field eta(x) [Pa s] (write its values, then solve).
  dolfinx::fem::Function<double>& viscosity() override { return *_viscosity; }
  /// The P1 yield stress field tau_y(x) [Pa].
  dolfinx::fem::Function<double>& yield_stress() override { return *_yield_stress; }

  /// @brief Rigid pipe velocity (U_x, U_y) [m/s] imposed on the pipe boundary.
  void set_pipe_velocity(std::array<double, 2> velocity) override;

  /// @brief Target regularisation parameter (m [s] or epsilon [1/s]).
  void set_regularization_parameter(double value) override;

  /// @brief Solve from the current state (warm or cold start): damped
  /// Newton at the target regularisation; if that fails, continuation in the
  /// regularisation (if enabled) from the last good state.
  FlowSolveStats solve() override;

  /// @brief Solve the flow and the pipe velocity together: Newton on
  /// (u, p, U) with the pipe velocity law bordering the flow Jacobian (one
  /// LU factorisation and two back-substitutions per iteration per free
  /// component), so the coupling is implicit and stable for any pipe mass,
  /// including zero. Same fallback (continuation) as solve().
  /// @pre primal formulation; on the half tank only U_y may be free.
  FlowSolveStats solve_coupled(const PipeVelocityLaw& law) override;
  std::optional<double> pipe_force_tangent(int component) override;

  /// Pipe velocity (U_x, U_y) of the current state [m/s].
  std::array<double, 2> pipe_velocity() const override { return _U; }

  /// @brief Multiply the velocity field (and the pipe velocity) by `factor`:
  /// an initial guess for a new pipe velocity when the flow pattern changes
  /// slowly (Stokes flow is linear in the velocity for a Newtonian fluid).
  void scale_velocity(double factor) override;

  /// @brief Keep a copy of the current state (flow and pipe velocity).
  void checkpoint() override;
  /// @brief Return to the last checkpoint().
  void restore_checkpoint() override;
  void save_state(io::StateArchive& archive, const std::string& prefix) const override;
  void load_state(const io::StateArchive& archive, const std::string& prefix) override;
  void drop_factorization() override { _factorized = false; }

  /// @brief Force on the pipe from the last solve (collective).
  PipeForce pipe_force() override;

  /// @brief Viscous + plastic dissipation rate [W/m], full pipe domain.
  double dissipation() override;

  /// @brief Forget the solution (next solve is a cold start).
  void reset() override;

  /// @brief Set the state of a fluid at rest around a pipe at rest: u = 0
  /// and the hydrostatic pressure p = rho g (surface_elevation - y), the
  /// exact solution of Eqs. (1)-(3), (8) for any yield stress and viscosity.
  /// The discrete solution differs by O(h^3) on curved cells (the P1
  /// pressure is linear in the reference cell, not in x), so this is an
  /// initial guess; the force at rest is Archimedes' buoyancy.
  /// @pre gravity vertical; pipe velocity 0; the surface at y = surface_elevation
  void set_rest_state(double surface_elevation) override;

  /// True once a solve converged (or a state was carried over) and the
  /// state was not reset since.
  bool has_solution() const override { return _has_solution; }

  /// @brief Initial guess from the state of a solver on another mesh of the
  /// same domain (a regenerated mesh): u and p evaluated at this mesh's dof
  /// coordinates (StateTransfer), pipe velocity and regularisation copied.
  /// Collective. @pre same formulation
  void initial_guess_from(const FlowSolver& other) override;

  /// @brief A posteriori error indicator per owned cell, eta_K^2 [W/m]:
  /// the energy-weighted gap between the discrete deviatoric stress and its
  /// continuous recovery (forms/bingham_stokes.py), an estimate of each
  /// cell's share of the error in the dissipation rate F_drag U. Collective.
  /// @pre primal formulation
  std::vector<double> cell_error_indicator() override;

  /// @brief Output fields of the current state (collective): velocity (P2),
  /// pressure (P2 interpolation of P1, matching the geometry for XDMF),
  /// and cell fields shear rate, effective viscosity, yielded indicator.
  std::shared_ptr<const dolfinx::fem::Function<double>> velocity_field() const override;
  std::vector<std::shared_ptr<const dolfinx::fem::Function<double>>>
  output_fields() override;

  /// Number of global unknowns.
  std::int64_t num_dofs() const override;
  /// The mesh.
  std::shared_ptr<dolfinx::mesh::Mesh> mesh() const override { return _mesh; }
  /// The parameters.
  const FlowParameters& parameters() const override { return _p; }
  /// True if the domain is the half tank (forces are doubled to the full pipe).
  bool half_domain() const override { return _half; }

private:
  /// Newton at the current constants; returns iterations, or minus the
  /// iterations spent on failure.
  using Coefficients
      = std::map<std::string, std::shared_ptr<const dolfinx::fem::Function<double>>>;
  using Constants = std::map<std::string, std::shared_ptr<const dolfinx::fem::Constant<double>>>;
  using Subdomains
      = std::map<dolfinx::fem::IntegralType, const dolfinx::mesh::MeshTags<int>*>;
  void create_forms(bool mixed, const char* state);
  void create_primal_forms(const Coefficients& coefficients, const Constants& constants,
                           const Subdomains& subdomains);
  void create_solver(bool mixed);
  double residual_norm(std::array<double, 2>& R);
  bool start_dual();
  /// One linear solve; `chord`: with the last factors, the Jacobian not refactored.
  KSPConvergedReason solve_linearised(bool chord = false);
  std::string linear_failure(KSPConvergedReason reason);
  std::array<double, 6> increment_norms() const;
  double line_search(bool converged, double r, double& r_new, const std::array<double, 2>& dU,
                     std::array<double, 2>& R);
  int newton(double rtol, std::string& why, int patience);
  void set_sharpness(double s);
  double sharpness_of(double parameter) const;
  double parameter_of(double sharpness) const;

  /// The carried dual by cell (values, keys: gmsh cell x 3 + local dof).
  std::pair<std::vector<double>, std::vector<std::int64_t>> dual_by_cell() const;

  FlowParameters _p;
  MPI_Comm _comm;
  std::unique_ptr<FlowProblem> _problem; // spaces, rheology, conditions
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
  /// The response to a unit velocity of pipe component i through the kept
  /// factors (_column, _row, _column_solution); false if the solve failed.
  bool unit_response(int i);
  /// Newton update of the bordered (flow + pipe velocity) system; returns
  /// the pipe-velocity increments (x <- x - dx, U <- U - dU).
  /// (empty if a linear solve failed). `chord`: the last iteration's unit
  /// responses, column and row are reused with its factors.
  std::optional<std::array<double, 2>>
  bordered_increment(const std::array<double, 2>& R, bool chord);
  /// Reaction force of the current residual (full pipe) [N/m].
  std::array<double, 2> reaction_of_residual();
  std::optional<PipeVelocityLaw> _law;
  std::shared_ptr<dolfinx::fem::Function<double>> _rigid_mode, _checkpoint_w;
  std::array<double, 2> _checkpoint_U = {0, 0};
  bool _checkpoint_has_solution = false;
  std::shared_ptr<dolfinx::fem::Form<double>> _rigid_column, _rigid_row;
  // The same for the primal-dual Jacobian, and whether this iteration's
  // Jacobian is that one (the bordered column and row follow it).
  std::shared_ptr<dolfinx::fem::Form<double>> _rigid_column_pd, _rigid_row_pd;
  bool _jacobian_primal_dual = false;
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
