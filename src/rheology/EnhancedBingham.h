// liquepipe — Bingham parameters of re-consolidating liquefied sand (paper
// Eqs. 4–7): yield stress and viscosity grow linearly with p'.
#pragma once

#include "common/dolfinx_fwd.h"

#include <functional>
#include <string>

namespace liquepipe
{
class Reconsolidation1D;

/// @brief Parameters of Eqs. (4)–(7), SI units. Defaults: Table 3, pipe
/// flotation (A_tau_y = M/sqrt(3) with M = 1.2).
struct EnhancedBinghamParameters
{
  double yield_stress_liquefied = 0.0;   ///< tau_y^0 [Pa] (r_u = 1)
  double viscosity_liquefied = 2200.0;   ///< eta^0 [Pa s] (r_u = 1)
  double yield_stress_gain = 0.6928;     ///< A_tau_y [-], Eq. (6)
  double viscosity_gain = 20.0;          ///< A_eta [Pa s/Pa = s], Eq. (7)

  /// @brief Throws std::invalid_argument naming the field.
  void validate() const;
  /// @brief Human-readable listing.
  std::string describe() const;
};

/// @brief tau_y(p') and eta(p') of Eqs. (4)–(7), and their transfer onto the
/// P1 rheology fields of the 2D flow solver from a 1D consolidation state.
class EnhancedBingham
{
public:
  explicit EnhancedBingham(const EnhancedBinghamParameters& parameters);

  /// Eqs. (4), (6): tau_y = tau_y^0 + A_tau_y p' [Pa]; p' < 0 counts as 0.
  double yield_stress(double p_eff) const;
  /// Eqs. (5), (7): eta = eta^0 + A_eta p' [Pa s]; p' < 0 counts as 0.
  double viscosity(double p_eff) const;

  /// @brief Set eta and tau_y at every dof of the two (P1, same space)
  /// fields from p'(z) of `consolidation`, with the depth of a 2D point
  /// z = surface_elevation - y (y up in the 2D mesh, z down in the 1D one).
  /// No communication: the consolidation answers on every rank.
  void fill(const Reconsolidation1D& consolidation, double surface_elevation,
            dolfinx::fem::Function<double>& viscosity,
            dolfinx::fem::Function<double>& yield_stress) const;

  /// @brief As above with p' given as a function of depth z [m] -> [Pa]
  /// (e.g. a ConsolidationHistory at one time); optionally also writes p'
  /// itself into `p_eff` (same space).
  void fill(const std::function<double(double)>& p_eff_at_depth,
            double surface_elevation, dolfinx::fem::Function<double>& viscosity,
            dolfinx::fem::Function<double>& yield_stress,
            dolfinx::fem::Function<double>* p_eff = nullptr) const;

  /// @brief As above with p' given at every node, as a function in the
  /// space of `viscosity` and `yield_stress` (the plane re-consolidation's
  /// local p'(x, y)).
  void fill(const dolfinx::fem::Function<double>& p_eff,
            dolfinx::fem::Function<double>& viscosity,
            dolfinx::fem::Function<double>& yield_stress) const;

  const EnhancedBinghamParameters& parameters() const { return _p; }

private:
  EnhancedBinghamParameters _p;
};

/// @brief Depth below the free surface of a 2D point at elevation y [m].
inline double depth_below_surface(double y, double surface_elevation)
{
  return surface_elevation - y;
}

} // namespace liquepipe
