#include "scene/DragScene.h"

#include <cmath>
#include <optional>
#include <string_view>

#include <fmt/format.h>

namespace liquepipe::io
{

DragSpec read_drag(Scene& scene)
{
  DragSpec s;
  s.name = read_scene_name(scene);
  s.domain = read_domain(scene);
  s.flow = read_flow_parameters(scene);
  s.fluid = read_fluid(scene);
  const double D = s.domain.pipe_diameter();
  auto direction = scene.numbers("drag.direction", std::vector<double>{1.0, 0.0},
                                 Range{-1, 1, true, true, ""});
  if (direction.size() != 2 or std::hypot(direction[0], direction[1]) < 1e-12)
    scene.fail("drag.direction", "must be a non-zero 2-vector [x, y]");
  const double dn = std::hypot(direction[0], direction[1]);
  s.direction = {direction[0] / dn, direction[1] / dn};
  if (s.domain.kind == "half_tank" and std::abs(s.direction[0]) > 0)
    scene.fail("drag.direction", "must be vertical [0, +-1] on a half_tank (symmetry line)");
  const std::vector<double> speeds = scene.numbers(
      "drag.speeds", std::nullopt, Range::between(0.0, 100.0, "m/s (pipes in soil: mm/s to m/s)"));
  if (speeds.empty())
    scene.fail("drag.speeds", "needs at least one speed");
  const std::vector<double> bingham
      = scene.numbers("drag.bingham_numbers", std::vector<double>{}, Range::between(0.0, 1e9));
  const std::vector<double> sweep = scene.numbers("drag.regularization_values",
                                                  std::vector<double>{},
                                                  Range{0.0, 1e10, false, true, ""});
  // (the exact-yield methods have no regularisation: every case of the
  // sweep would solve the same problem)
  const FlowMethodTraits& method = flow_method_traits(s.flow.method);
  const std::string_view regularized = flow_method_traits(FlowMethod::regularized_newton).key;
  if (!sweep.empty() and method.exact_yield)
    scene.fail("drag.regularization_values",
               fmt::format("sweeps the regularisation parameter of solver.method = \"{}\"; "
                           "solver.method = \"{}\" solves the exact yield stress, which has "
                           "none (every case would give the same force): set solver.method = "
                           "\"{}\", or remove drag.regularization_values",
                           regularized, method.key, regularized));
  if (!bingham.empty() and !sweep.empty())
    scene.fail("drag.regularization_values",
               "cannot be combined with drag.bingham_numbers (one sweep at a time)");
  if ((!bingham.empty() or !sweep.empty()) and speeds.size() != 1)
    scene.fail("drag.speeds", "must hold exactly one speed when sweeping Bingham "
                              "numbers or regularization values");
  // (Bi = tau_y D / (eta U): at U = 0 no yield stress gives the Bingham
  // number asked for)
  if (!bingham.empty() and !(speeds[0] > 0))
    scene.fail("drag.speeds", "must be > 0 m/s when sweeping drag.bingham_numbers "
                              "(Bi = tau_y D / (eta U))");
  s.sequence = read_mesh_sequence(scene, s.domain);
  s.xdmf = scene.flag("output.xdmf", true);
  s.plots = scene.flag("output.plots", true);
  scene.check_no_unknown_keys();
  // The cases: (U, tau_y, m-or-epsilon); Bi = tau_y D / (eta U).
  const double reg = s.flow.newton.regularization_parameter;
  if (!bingham.empty())
    for (double Bi : bingham)
      s.cases.push_back({speeds[0], Bi * s.fluid.viscosity * speeds[0] / D, reg});
  else if (!sweep.empty())
    for (double r : sweep)
      s.cases.push_back({speeds[0], s.fluid.yield_stress, r});
  else
    for (double U : speeds)
      s.cases.push_back({U, s.fluid.yield_stress, reg});
  return s;
}

} // namespace liquepipe::io
