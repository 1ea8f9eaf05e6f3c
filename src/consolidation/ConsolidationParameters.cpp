#include "consolidation/ConsolidationParameters.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace liquepipe
{

namespace
{
void require(bool ok, const std::string& what)
{
  if (!ok)
    throw std::invalid_argument("consolidation parameters: " + what);
}
std::string num(double x)
{
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}
} // namespace

void ConsolidationParameters::validate() const
{
  require(layer_thickness > 0, "layer_thickness must be > 0 m, got "
                                   + num(layer_thickness));
  require(unit_weight_water > 0, "unit_weight_water must be > 0");
  require(unit_weight_saturated > unit_weight_water,
          "unit_weight_saturated (" + num(unit_weight_saturated)
              + ") must exceed unit_weight_water (" + num(unit_weight_water)
              + ")");
  require(initial_void_ratio > 0, "initial_void_ratio must be > 0");
  // 0: a soil that did not liquefy (a native zone around a trench).
  require(initial_pore_pressure_ratio >= 0 and initial_pore_pressure_ratio <= 1,
          "initial_pore_pressure_ratio must be in [0, 1]");
  require(C_T > 0 and permeability > 0, "permeabilities must be > 0");
  require(alpha >= 0 and alpha <= 1.5, "alpha must be in [0, 1.5], got "
                                           + num(alpha));
  require(chi > 0 and reference_stress > 0 and oedometer_stiffness > 0,
          "stiffness parameters must be > 0");
  require(sigma_v_eff_floor > 0, "sigma_v_eff_floor must be > 0 Pa");
  require(cells >= 2, "cells must be >= 2");
  require(mesh_grading >= 1.0 / 1000 and mesh_grading <= 1000,
          "mesh_grading must be in [1e-3, 1e3]");
  require(initial_step > 0 and min_step > 0 and max_step >= initial_step
              and min_step <= initial_step,
          "need 0 < min_step <= initial_step <= max_step");
  require(step_growth > 1, "step_growth must be > 1");
  require(target_change > 0 and target_change < 1,
          "target_change must be in (0, 1)");
  require(time_tolerance > 0 and time_tolerance < 1,
          "time_tolerance must be in (0, 1)");
  require(max_step_failures >= 1 and newton_max_iterations >= 1,
          "iteration limits must be >= 1");
  require(newton_tolerance > 0, "newton_tolerance must be > 0");
}

std::string ConsolidationParameters::describe() const
{
  std::ostringstream s;
  s << "re-consolidation parameters (SI):\n"
    << "  H = " << layer_thickness << " m, gamma_sat = " << unit_weight_saturated
    << " N/m3, gamma_w = " << unit_weight_water << " N/m3, e0 = "
    << initial_void_ratio << ", r_u(0) = " << initial_pore_pressure_ratio
    << "\n";
  if (permeability_law == PermeabilityLaw::adamidis2016)
    s << "  permeability: Eq. (13), C_T = " << C_T << " m/s\n";
  else
    s << "  permeability: constant k = " << permeability << " m/s\n";
  if (stiffness_law == StiffnessLaw::janbu)
    s << "  stiffness: Eq. (14), chi = " << chi << ", alpha = " << alpha
      << ", sigma_ref = " << reference_stress
      << " Pa, sigma_v_eff_floor = " << sigma_v_eff_floor << " Pa\n";
  else
    s << "  stiffness: constant E_oed = " << oedometer_stiffness << " Pa\n";
  s << "  mesh: " << cells << " P1 cells, grading " << mesh_grading << "\n"
    << "  steps: initial " << initial_step << " s, max " << max_step
    << " s, local error " << time_tolerance << " gamma'H, max change "
    << target_change << " gamma'H, growth "
    << step_growth << "\n"
    << "  Newton: tol " << newton_tolerance << " gamma'H, max "
    << newton_max_iterations << " iterations";
  return s.str();
}

} // namespace liquepipe
