#include "flow/FlowSolver.h"

#include <cmath>
#include <stdexcept>

#include <numbers>

#include "flow/AugmentedLagrangian.h"
#include "flow/BinghamStokes.h"
#include "flow/InteriorPoint.h"

namespace liquepipe
{

std::array<double, 2> hydrostatic_force(double density, double diameter,
                                        std::array<double, 2> gravity)
{
  const double area = std::numbers::pi * diameter * diameter / 4;
  return {-density * area * gravity[0], -density * area * gravity[1]};
}

void check_velocity_law(const PipeVelocityLaw& law, bool half_domain)
{
  if (half_domain and law.free[0])
    throw std::invalid_argument(
        "the half tank only allows vertical pipe motion (U_x is not free)");
  for (int i = 0; i < 2; ++i)
    if (law.free[i] and !(law.stiffness[i] >= 0 and std::isfinite(law.load[i])))
      throw std::invalid_argument("pipe velocity law: stiffness must be >= 0 "
                                  "and the load finite");
}

std::unique_ptr<FlowSolver> make_flow_solver(const meshing::Domain& domain,
                                             const FlowParameters& parameters)
{
  if (parameters.method == FlowMethod::augmented_lagrangian)
    return std::make_unique<AugmentedLagrangian>(domain, parameters);
  if (parameters.method == FlowMethod::interior_point)
    return std::make_unique<InteriorPoint>(domain, parameters);
  return std::make_unique<BinghamStokes>(domain, parameters);
}

} // namespace liquepipe
