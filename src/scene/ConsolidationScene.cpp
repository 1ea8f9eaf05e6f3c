#include "scene/ConsolidationScene.h"

#include <algorithm>
#include <fmt/format.h>
#include <cmath>
#include <optional>

namespace liquepipe::io
{

namespace
{
/// The soil's unit weights, e0, r_u,0 and the laws of Eqs. (13)-(14) at the
/// keys `prefix` + soil.*, permeability.*, stiffness.*. A zone (`zone`
/// given: the base soil) takes the base's values as defaults; the base soil
/// must give the keys without defaults.
void read_soil_laws(Scene& s, const std::string& prefix, ConsolidationParameters& p,
                    const ConsolidationParameters* zone)
{
  auto fb = [&](double base_value) -> std::optional<double>
  {
    if (zone)
      return base_value;
    return std::nullopt;
  };
  const Range pos_nm3 = Range::positive("N/m^3");
  // Upper bounds: the largest values a soil deposit or a test can have (the
  // solver fails at once far beyond them, with a message that cannot name
  // the cause; e.g. 1e300).
  if (!zone)
    p.unit_weight_water = s.number("soil.unit_weight_water", 9.81e3, pos_nm3);
  p.unit_weight_saturated = s.number(
      prefix + "soil.unit_weight_saturated", fb(p.unit_weight_saturated),
      Range{p.unit_weight_water, 1e6, false, true, "N/m^3 (above unit_weight_water)"});
  p.initial_void_ratio = s.number(prefix + "soil.initial_void_ratio", fb(p.initial_void_ratio),
                                  Range::between(0.05, 5.0));
  p.initial_pore_pressure_ratio = s.number(
      prefix + "soil.initial_pore_pressure_ratio", zone ? p.initial_pore_pressure_ratio : 1.0,
      Range{0.0, 1.0, true, true, "(0: a soil that did not liquefy)"});

  const std::string klaw = s.choice(
      prefix + "permeability.law",
      p.permeability_law == PermeabilityLaw::constant ? "constant" : "adamidis2016",
      {"adamidis2016", "constant"});
  const Range k_range{0.0, 1.0, false, true, "m/s (clean gravel ~1e-2)"};
  if (klaw == "adamidis2016")
  {
    p.permeability_law = PermeabilityLaw::adamidis2016;
    p.C_T = s.number(prefix + "permeability.C_T", fb(p.C_T), k_range);
  }
  else
  {
    p.permeability_law = PermeabilityLaw::constant;
    p.permeability = s.number(prefix + "permeability.value", fb(p.permeability), k_range);
  }

  const std::string elaw = s.choice(prefix + "stiffness.law",
                                    p.stiffness_law == StiffnessLaw::constant ? "constant" : "janbu",
                                    {"janbu", "constant"});
  if (elaw == "janbu")
  {
    p.stiffness_law = StiffnessLaw::janbu;
    // Ranges from Muir Wood (2009), quoted below Eq. (14).
    p.chi = s.number(prefix + "stiffness.chi", fb(p.chi), Range::between(1.0, 1e6));
    p.alpha = s.number(prefix + "stiffness.alpha", fb(p.alpha), Range::between(0.0, 1.5));
    p.reference_stress = s.number(prefix + "stiffness.reference_stress", p.reference_stress,
                                  Range{0.0, 1e8, false, true, "Pa"});
    p.sigma_v_eff_floor = s.number(
        prefix + "stiffness.sigma_v_eff_floor", p.sigma_v_eff_floor,
        Range{0.0, 1e6, false, true, "Pa (a floor of the effective stress of a liquefied "
                                     "layer)"});
  }
  else
  {
    p.stiffness_law = StiffnessLaw::constant;
    p.oedometer_stiffness = s.number(prefix + "stiffness.value", fb(p.oedometer_stiffness),
                                     Range{0.0, 1e11, false, true, "Pa"});
  }
}
} // namespace

ConsolidationParameters read_zone_soil(Scene& s, const std::string& prefix,
                                       const ConsolidationParameters& base)
{
  ConsolidationParameters p = base;
  read_soil_laws(s, prefix, p, &base);
  return p;
}

ConsolidationParameters read_consolidation_parameters(Scene& s)
{
  ConsolidationParameters p;
  p.layer_thickness = s.number("soil.layer_thickness", std::nullopt,
                               Range{0.0, 1000.0, false, true, "m"});
  read_soil_laws(s, "", p, nullptr);

  // 200 cells resolve the layer to 1e-4 (demos/consolidation/README.md);
  // 20000 still run in seconds per output.
  p.cells = int(s.integer("consolidation_mesh.cells", p.cells,
                          Range::between(2, 20000)));
  p.mesh_grading = s.number("consolidation_mesh.grading", p.mesh_grading,
                            Range::between(1e-3, 1e3));

  const std::string t = "consolidation_time.";
  p.initial_step = s.number(t + "initial_step", p.initial_step,
                            Range::positive("s"));
  p.max_step = s.number(t + "max_step", p.max_step,
                        Range::at_least(p.initial_step, "s (>= initial_step)"));
  p.min_step = s.number(t + "min_step", std::min(p.min_step, p.initial_step),
                        Range{0.0, p.initial_step, false, true,
                              "s (<= initial_step)"});
  p.step_growth = s.number(t + "step_growth", p.step_growth,
                           Range{1.0, 10.0, false, true, ""});
  p.time_tolerance = s.number(t + "time_tolerance", p.time_tolerance,
                              Range{0.0, 0.1, false, true, "(fraction of gamma' H)"});
  p.target_change = s.number(t + "target_change", p.target_change,
                             Range{0.0, 0.5, false, true, "(fraction of gamma' H)"});
  p.max_step_failures = int(s.integer(t + "max_failures", p.max_step_failures,
                                      Range::between(1, 1000)));
  p.newton_max_iterations = int(s.integer(
      t + "newton_max_iterations", p.newton_max_iterations, Range::between(1, 1000)));
  p.newton_tolerance = s.number(t + "newton_tolerance", p.newton_tolerance,
                                Range{0.0, 1e-2, false, true, "(fraction of gamma' H)"});
  p.validate();
  return p;
}

ConsolidationOutput read_consolidation_output(Scene& s,
                                              const ConsolidationParameters& p, bool depths)
{
  ConsolidationOutput o;
  o.end_time = s.number("time.end_time", std::nullopt, Range::positive("s"));
  const double interval = s.number("output.interval", o.end_time / 30,
                                   Range::positive("s"));
  std::vector<double> extra = s.numbers(
      "output.times", std::vector<double>{},
      Range::between(0.0, o.end_time, "s (within [0, time.end_time])"));
  if (o.end_time / interval > ConsolidationOutput::max_outputs)
    s.fail("output.interval",
           fmt::format("time.end_time / output.interval = {:.3g} isochrone outputs; "
                       "at most {:g} (output.interval >= {:.6g} s for time.end_time "
                       "= {:g} s)",
                       o.end_time / interval, ConsolidationOutput::max_outputs,
                       o.end_time / ConsolidationOutput::max_outputs, o.end_time));
  o.interval = interval;
  o.extra_times = extra;
  std::sort(o.extra_times.begin(), o.extra_times.end());

  if (depths)
    o.depths = s.numbers("output.depths", std::vector<double>{},
                         Range::between(0.0, p.layer_thickness,
                                        "m (within the layer, 0 <= z <= H)"));
  o.xdmf = s.flag("output.xdmf", true);
  o.plots = s.flag("output.plots", true);
  return o;
}

double ConsolidationOutput::next_time(double t) const
{
  const double tol = 1e-6 * end_time;
  double next = end_time;
  // Multiples of the interval: i interval for i = 1 .. floor(end/interval).
  const double n = std::floor(end_time / interval + 1e-9);
  double k = std::floor((t + tol) / interval) + 1;
  while (k > 1 and (k - 1) * interval > t + tol)
    k -= 1;
  while (k * interval <= t + tol)
    k += 1;
  if (k <= n)
    next = std::min(next, k * interval);
  auto it = std::upper_bound(extra_times.begin(), extra_times.end(), t + tol);
  if (it != extra_times.end())
    next = std::min(next, *it);
  return next;
}

} // namespace liquepipe::io
