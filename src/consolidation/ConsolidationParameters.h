// liquepipe — the parameters of the re-consolidation (paper Eqs. 10–14),
// shared by the column (Reconsolidation1D) and plane (PlaneConsolidation)
// models.
#pragma once

#include <stdexcept>
#include <string>

namespace liquepipe
{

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

/// Statistics of one call to ConsolidationSolver::advance_to().
struct AdvanceStats
{
  int steps = 0;             ///< accepted time steps
  int rejected = 0;          ///< rejected attempts (Newton failure, too large a change)
  int newton_iterations = 0; ///< total over accepted and rejected attempts
  double last_step = 0;      ///< last accepted step [s]
};

/// @brief Failure of the time integration (Newton divergence that step
/// cutting could not cure). The message says when and why.
class ConsolidationError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

} // namespace liquepipe
