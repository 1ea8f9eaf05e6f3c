#include "flow/FlowSolver.h"

#include <numbers>

#include "flow/AugmentedLagrangian.h"
#include "flow/BinghamStokes.h"

namespace liquepipe
{

std::array<double, 2> hydrostatic_force(double density, double diameter,
                                        std::array<double, 2> gravity)
{
  const double area = std::numbers::pi * diameter * diameter / 4;
  return {-density * area * gravity[0], -density * area * gravity[1]};
}

std::unique_ptr<FlowSolver> make_flow_solver(const meshing::Domain& domain,
                                             const FlowParameters& parameters)
{
  if (parameters.method == FlowMethod::augmented_lagrangian)
    return std::make_unique<AugmentedLagrangian>(domain, parameters);
  return std::make_unique<BinghamStokes>(domain, parameters);
}

} // namespace liquepipe
