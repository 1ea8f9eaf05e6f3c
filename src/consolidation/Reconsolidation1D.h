// liquepipe — 1D nonlinear post-liquefaction re-consolidation (Eqs. 10–14).
#pragma once

#include "format/StateArchive.h"

#include "common/dolfinx_fwd.h"

#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <mpi.h>

namespace liquepipe
{
class NewtonSystem;

/// Permeability laws k(e, sigma'_v).
enum class PermeabilityLaw
{
  adamidis2016, ///< Eq. (13): k = C_T e^3/(1+e) [1 + 0.2 exp(-100 sigma'_v[kPa])]
  constant      ///< k = permeability (linear Terzaghi when stiffness is too)
};

/// Oedometer stiffness laws E_oed(sigma'_v).
enum class StiffnessLaw
{
  janbu,   ///< Eq. (14): E_oed = chi sigma_ref (sigma'_v/sigma_ref)^alpha
  constant ///< E_oed = oedometer_stiffness
};

/// @brief Parameters of the 1D re-consolidation problem, SI units.
/// Defaults are Table 2 set 1 (Horsten 2016 sample #2).
struct ConsolidationParameters
{
  // Layer and soil
  double layer_thickness = 1.2;           ///< H [m]
  double unit_weight_saturated = 18.4e3;  ///< gamma_sat [N/m^3]
  double unit_weight_water = 9.81e3;      ///< gamma_w [N/m^3]
  double initial_void_ratio = 0.88;       ///< e0 [-]
  double initial_pore_pressure_ratio = 1; ///< r_u(t=0): 1 = fully liquefied

  PermeabilityLaw permeability_law = PermeabilityLaw::adamidis2016;
  double C_T = 4e-4;           ///< Eq. (13) [m/s]
  double permeability = 1e-4;  ///< constant law [m/s]

  StiffnessLaw stiffness_law = StiffnessLaw::janbu;
  double chi = 730;                ///< Eq. (14) [-]
  double alpha = 1.15;             ///< Eq. (14) [-], 0 <= alpha <= 1.5
  double reference_stress = 1e5;   ///< sigma'_ref [Pa]
  double oedometer_stiffness = 1e6; ///< constant law [Pa]
  /// Floor on sigma'_v inside E_oed [Pa]: regularises the degenerate start
  /// (E_oed = 0 at sigma'_v = 0) and keeps E_oed >= E_oed(floor) > 0.
  double sigma_v_eff_floor = 1.0;

  // Discretisation
  int cells = 200;            ///< P1 cells over the layer
  double mesh_grading = 1.0;  ///< ratio of bottom to top cell size (>= 1 refines the top)

  // Time stepping (backward Euler, adaptive)
  double initial_step = 1e-3; ///< [s]
  double min_step = 1e-9;     ///< [s]; below it the solver gives up
  double max_step = 10.0;     ///< [s]
  double step_growth = 1.5;   ///< max growth factor after an easy step
  /// Target local truncation error of a backward-Euler step (max over the
  /// nodes, estimated from the linear predictor), as a fraction of gamma' H:
  /// the step size follows it (accuracy control).
  double time_tolerance = 1e-4;
  /// Cap on the change of u_e per step, as a fraction of gamma' H.
  double target_change = 0.05;
  int max_step_failures = 12; ///< consecutive failed attempts before giving up

  // Newton
  int newton_max_iterations = 25;
  /// Converged when max |delta u_e| <= newton_tolerance * gamma' H
  double newton_tolerance = 1e-9;
  /// Newton steps with at most this many iterations let the step grow
  int newton_fast_iterations = 4;

  /// Buoyant unit weight gamma' = gamma_sat - gamma_w [N/m^3].
  double buoyant_unit_weight() const
  {
    return unit_weight_saturated - unit_weight_water;
  }

  /// @brief Checks consistency; throws std::invalid_argument naming the field.
  void validate() const;

  /// @brief Multi-line human-readable listing (printed at start-up).
  std::string describe() const;
};

/// @brief Piecewise-linear interpolation of nodal values at depth z [m],
/// clamped to the nodes' range. @pre z_nodes sorted ascending, same size.
double interpolate_profile(std::span<const double> z_nodes,
                           std::span<const double> values, double z);

/// Statistics of one call to Reconsolidation1D::advance_to().
struct AdvanceStats
{
  int steps = 0;             ///< accepted time steps
  int rejected = 0;          ///< rejected attempts (Newton failure, too large a change)
  int newton_iterations = 0; ///< total over accepted and rejected attempts
  double last_step = 0;      ///< last accepted step [s]
};

/// @brief Nodal profile of the consolidation state, ordered by depth.
struct ConsolidationProfile
{
  std::vector<double> z, u_e, sigma_v_eff, p_eff, void_ratio, permeability,
      oedometer_stiffness;
};

/// @brief Failure of the time integration (Newton divergence that step
/// cutting could not cure). The message says when and why.
class ConsolidationError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

/// @brief 1D re-consolidation solver: Eq. (11) in conservative form with
/// Eq. (12) integrated in closed form, backward Euler, Newton with the exact
/// UFL Jacobian, adaptive steps. Depth z is positive downwards, 0 <= z <= H.
///
/// The mesh lives on `comm`: MPI_COMM_WORLD for the stand-alone `consolidate`
/// command, MPI_COMM_SELF when a 2D solver embeds it (redundant on each rank,
/// the problem is tiny). Queries are answered on every rank from a gathered
/// copy of the nodal values, so they need no communication.
class Reconsolidation1D
{
public:
  /// @brief Build mesh, spaces, forms and solver; sets u_e(z,0) = r_u gamma' z.
  Reconsolidation1D(MPI_Comm comm, const ConsolidationParameters& parameters);
  ~Reconsolidation1D();
  Reconsolidation1D(const Reconsolidation1D&) = delete;
  Reconsolidation1D& operator=(const Reconsolidation1D&) = delete;

  /// @brief Advance the solution to time `t` [s] with adaptive backward Euler
  /// steps; `t` is hit exactly. Collective on the communicator.
  /// @pre t >= time()
  /// @throws ConsolidationError if the steps cannot be completed.
  AdvanceStats advance_to(double t);

  /// @brief Take one accepted adaptive step, never past `t` (lands on it
  /// exactly when it is reached). Collective.
  /// @pre t > time()
  AdvanceStats advance_one_step(double t);

  /// Current time [s].
  double time() const { return _time; }

  /// Relative tolerance of fully_reconsolidated().
  static constexpr double reconsolidated_tolerance = 1e-6;
  /// @brief True once the layer has fully re-consolidated: U >= 1 - 1e-6 and
  /// max |u_e| <= 1e-6 max u_e(z, 0). From then on u_e, and with it p'
  /// (Eq. 10), the void ratio and the settlement, change by less than that:
  /// the state is final.
  bool fully_reconsolidated() const;
  /// @brief Move the clock to t without stepping: the state is final.
  /// @pre fully_reconsolidated() and t >= time()
  void hold_until(double t);

  /// @brief Store the state (u_e and its history, the step controller, the
  /// accumulated diagnostics), this rank's part, under `prefix`.
  void save_state(io::StateArchive& archive, const std::string& prefix) const;
  /// @brief Continue from a state stored by save_state() (same parameters).
  void load_state(const io::StateArchive& archive, const std::string& prefix);

  /// @brief Excess pore pressure u_e(z) [Pa] at depth z [m] (clamped to the layer).
  double excess_pore_pressure(double z) const;

  /// @brief Mean effective stress p'(z) = -Delta u_e (Eq. 10) [Pa].
  double mean_effective_stress(double z) const;

  /// @brief Vectorised p'(z) for many depths (e.g. all 2D mesh nodes).
  void mean_effective_stress(std::span<const double> z,
                             std::span<double> p_eff) const;

  /// @brief Full nodal profile (collective: evaluates the constitutive laws
  /// and refreshes output_fields()).
  ConsolidationProfile profile();

  /// @brief P1 fields on the 1D mesh for XDMF output, as of the last
  /// profile() call: u_e, sigma_v_eff, p_eff, void_ratio, permeability,
  /// oedometer_stiffness (SI).
  std::vector<std::shared_ptr<const dolfinx::fem::Function<double>>>
  output_fields() const;

  /// Surface settlement [m] from the change of e: int ln((1+e0)/(1+e)) dz.
  double settlement() const { return _settlement; }
  /// Small-strain settlement [m]: int (e0 - e)/(1 + e0) dz.
  double settlement_small_strain() const { return _settlement_small; }
  /// Water volume per unit area expelled through the top since t = 0 [m].
  double expelled_water() const { return _expelled_water; }
  /// Average degree of dissipation U = 1 - int u_e dz / int u_e(t=0) dz [-].
  double degree_of_dissipation() const { return _degree; }
  /// Largest u_e in the layer [Pa].
  double max_excess_pore_pressure() const;
  /// Smallest u_e in the layer [Pa].
  double min_excess_pore_pressure() const;

  /// The parameters the solver was built with.
  const ConsolidationParameters& parameters() const { return _p; }
  /// Number of unknowns (nodes).
  std::int64_t num_dofs() const;
  /// The 1D mesh (z along x[0]) and u_e as a dolfinx function, for output.
  std::shared_ptr<dolfinx::mesh::Mesh> mesh() const { return _mesh; }
  std::shared_ptr<dolfinx::fem::Function<double>> excess_pore_pressure_function()
      const
  {
    return _u;
  }
  /// Node depths of the gathered profile [m], ordered.
  const std::vector<double>& node_depths() const { return _z_nodes; }
  /// Nodal u_e of the gathered profile [Pa], same order.
  const std::vector<double>& nodal_excess_pore_pressure() const
  {
    return _u_nodes;
  }

private:
  using Coefficients
      = std::map<std::string, std::shared_ptr<const dolfinx::fem::Function<double>>>;
  using Constants = std::map<std::string, std::shared_ptr<const dolfinx::fem::Constant<double>>>;
  /// Geometric grading: cell sizes grow by a constant ratio from the
  /// drained top (steep gradients early on) to the base.
  void grade_mesh();
  /// Node depths gathered once, sorted (the ordering of owned dofs is fixed).
  void order_nodes();
  /// Output fields, filled by compiled UFL expressions (one source of truth
  /// for the constitutive laws).
  void create_output_fields(const Coefficients& coefficients, const Constants& constants);

  /// One backward-Euler step of size dt from the current state; returns the
  /// number of Newton iterations, or -1 on failure (state restored).
  int try_step(double dt, double& max_change, double& error_estimate);
  void update_diagnostics(double dt_step);
  void gather_nodal_values();
  /// Owned values of a P1 function on all ranks, ordered by depth.
  std::vector<double> gather(const dolfinx::fem::Function<double>& f) const;
  double interpolate(const std::vector<double>& values, double z) const;

  ConsolidationParameters _p;
  MPI_Comm _comm;
  std::shared_ptr<dolfinx::mesh::Mesh> _mesh;
  std::shared_ptr<dolfinx::fem::FunctionSpace> _V;
  std::shared_ptr<dolfinx::fem::Function<double>> _u, _u_previous, _u_initial,
      _du, _u_older, _psi_previous, _psi_initial;
  std::shared_ptr<dolfinx::fem::Expression<double>> _psi_expression;
  double _previous_step = 0; // last accepted step [s], 0 before the first
  std::shared_ptr<dolfinx::fem::Constant<double>> _dt;
  std::shared_ptr<dolfinx::fem::Form<double>> _F, _J, _settlement_form,
      _settlement_small_form, _u_integral_form;
  std::vector<std::shared_ptr<const dolfinx::fem::DirichletBC<double>>> _bcs;
  std::vector<std::int32_t> _top_dofs; // owned top (drained) dofs on this rank
  std::unique_ptr<NewtonSystem> _system;

  double _time = 0;
  double _next_dt;
  double _settlement = 0, _settlement_small = 0, _expelled_water = 0,
         _degree = 0, _u_integral_initial = 0;
  std::vector<double> _z_nodes, _u_nodes, _u_initial_nodes;
  // Output fields and the compiled expressions that fill them.
  std::vector<std::shared_ptr<dolfinx::fem::Function<double>>> _fields;
  std::vector<std::shared_ptr<dolfinx::fem::Expression<double>>> _expressions;
  std::vector<int> _gather_counts, _gather_displs;
  std::vector<std::size_t> _order; // gathered index -> depth order
};

} // namespace liquepipe
