#include "rheology/EnhancedBingham.h"

#include "consolidation/Reconsolidation1D.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/la/Vector.h>

namespace liquepipe
{

void EnhancedBinghamParameters::validate() const
{
  auto require = [](bool ok, const std::string& what)
  {
    if (!ok)
      throw std::invalid_argument("enhanced Bingham parameters: " + what);
  };
  require(yield_stress_liquefied >= 0, "yield_stress_liquefied must be >= 0 Pa");
  require(viscosity_liquefied > 0, "viscosity_liquefied must be > 0 Pa s");
  require(yield_stress_gain >= 0, "yield_stress_gain (A_tau_y) must be >= 0");
  require(viscosity_gain >= 0, "viscosity_gain (A_eta) must be >= 0 s");
}

std::string EnhancedBinghamParameters::describe() const
{
  std::ostringstream s;
  s << "enhanced Bingham (Eqs. 4-7): tau_y = " << yield_stress_liquefied
    << " Pa + " << yield_stress_gain << " p', eta = " << viscosity_liquefied
    << " Pa s + " << viscosity_gain << " s p'";
  return s.str();
}

EnhancedBingham::EnhancedBingham(const EnhancedBinghamParameters& parameters)
    : _p(parameters)
{
  _p.validate();
}

double EnhancedBingham::yield_stress(double p_eff) const
{
  return _p.yield_stress_liquefied + _p.yield_stress_gain * std::max(p_eff, 0.0);
}

double EnhancedBingham::viscosity(double p_eff) const
{
  return _p.viscosity_liquefied + _p.viscosity_gain * std::max(p_eff, 0.0);
}

void EnhancedBingham::fill(const Reconsolidation1D& consolidation,
                           double surface_elevation,
                           dolfinx::fem::Function<double>& viscosity_field,
                           dolfinx::fem::Function<double>& yield_stress_field) const
{
  fill([&](double z) { return consolidation.mean_effective_stress(z); },
       surface_elevation, viscosity_field, yield_stress_field);
}

void EnhancedBingham::fill(const std::function<double(double)>& p_eff_at_depth,
                           double surface_elevation,
                           dolfinx::fem::Function<double>& viscosity_field,
                           dolfinx::fem::Function<double>& yield_stress_field,
                           dolfinx::fem::Function<double>* p_eff_field) const
{
  auto V = viscosity_field.function_space();
  if (V != yield_stress_field.function_space()
      or (p_eff_field and p_eff_field->function_space() != V))
    throw std::invalid_argument("EnhancedBingham::fill: eta, tau_y and p' must "
                                "share one function space");
  // Dof coordinates of the current (possibly moved) mesh, owned and ghosts:
  // every value is set locally, so no ghost update is needed.
  const std::vector<double> x = V->tabulate_dof_coordinates(false);
  std::span<double> eta = viscosity_field.x()->mutable_array();
  std::span<double> tau = yield_stress_field.x()->mutable_array();
  assert(eta.size() == x.size() / 3);
  for (std::size_t i = 0; i < eta.size(); ++i)
  {
    const double z = depth_below_surface(x[3 * i + 1], surface_elevation);
    const double p = p_eff_at_depth(z);
    eta[i] = viscosity(p);
    tau[i] = yield_stress(p);
    if (p_eff_field)
      p_eff_field->x()->mutable_array()[i] = p;
  }
}

void EnhancedBingham::fill(const dolfinx::fem::Function<double>& p_eff,
                           dolfinx::fem::Function<double>& viscosity_field,
                           dolfinx::fem::Function<double>& yield_stress_field) const
{
  if (p_eff.function_space() != viscosity_field.function_space()
      or p_eff.function_space() != yield_stress_field.function_space())
    throw std::invalid_argument("EnhancedBingham::fill: eta, tau_y and p' must "
                                "share one function space");
  std::span<const double> p = p_eff.x()->array();
  std::span<double> eta = viscosity_field.x()->mutable_array();
  std::span<double> tau = yield_stress_field.x()->mutable_array();
  for (std::size_t i = 0; i < p.size(); ++i)
  {
    eta[i] = viscosity(p[i]);
    tau[i] = yield_stress(p[i]);
  }
}

} // namespace liquepipe
