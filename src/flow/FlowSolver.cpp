#include "FlowSolver.h"

#include "AugmentedLagrangian.h"
#include "BinghamStokes.h"

namespace liquepipe
{

std::unique_ptr<FlowSolver> make_flow_solver(const meshing::Domain& domain,
                                             const FlowParameters& parameters)
{
  if (parameters.method == FlowMethod::augmented_lagrangian)
    return std::make_unique<AugmentedLagrangian>(domain, parameters);
  return std::make_unique<BinghamStokes>(domain, parameters);
}

} // namespace liquepipe
