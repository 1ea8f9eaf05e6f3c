#include "ConsolidationScene.h"

#include <algorithm>
#include <cmath>

namespace liquepipe::io
{

ConsolidationParameters read_consolidation_parameters(Scene& s)
{
  ConsolidationParameters p;
  const Range pos_m = Range::positive("m"), pos_nm3 = Range::positive("N/m^3");
  p.layer_thickness = s.number("soil.layer_thickness", std::nullopt, pos_m);
  p.unit_weight_water = s.number("soil.unit_weight_water", 9.81e3, pos_nm3);
  p.unit_weight_saturated = s.number(
      "soil.unit_weight_saturated", std::nullopt,
      Range{p.unit_weight_water, 1e6, false, true, "N/m^3 (above unit_weight_water)"});
  p.initial_void_ratio = s.number("soil.initial_void_ratio", std::nullopt,
                                  Range::between(0.05, 5.0));
  p.initial_pore_pressure_ratio = s.number(
      "soil.initial_pore_pressure_ratio", 1.0, Range{0.0, 1.0, false, true, ""});

  const std::string klaw = s.choice("permeability.law", "adamidis2016",
                                    {"adamidis2016", "constant"});
  if (klaw == "adamidis2016")
  {
    p.permeability_law = PermeabilityLaw::adamidis2016;
    p.C_T = s.number("permeability.C_T", std::nullopt, Range::positive("m/s"));
  }
  else
  {
    p.permeability_law = PermeabilityLaw::constant;
    p.permeability
        = s.number("permeability.value", std::nullopt, Range::positive("m/s"));
  }

  const std::string elaw
      = s.choice("stiffness.law", "janbu", {"janbu", "constant"});
  if (elaw == "janbu")
  {
    p.stiffness_law = StiffnessLaw::janbu;
    // Ranges from Muir Wood (2009), quoted below Eq. (14).
    p.chi = s.number("stiffness.chi", std::nullopt, Range::between(1.0, 1e6));
    p.alpha = s.number("stiffness.alpha", std::nullopt, Range::between(0.0, 1.5));
    p.reference_stress = s.number("stiffness.reference_stress", 1e5,
                                  Range::positive("Pa"));
    p.sigma_v_eff_floor = s.number("stiffness.sigma_v_eff_floor",
                                   p.sigma_v_eff_floor, Range::positive("Pa"));
  }
  else
  {
    p.stiffness_law = StiffnessLaw::constant;
    p.oedometer_stiffness
        = s.number("stiffness.value", std::nullopt, Range::positive("Pa"));
  }

  p.cells = int(s.integer("consolidation_mesh.cells", p.cells,
                          Range::between(2, 1e6)));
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
                                              const ConsolidationParameters& p)
{
  ConsolidationOutput o;
  o.end_time = s.number("time.end_time", std::nullopt, Range::positive("s"));
  const double interval = s.number("output.interval", o.end_time / 30,
                                   Range::positive("s"));
  std::vector<double> extra = s.numbers(
      "output.times", std::vector<double>{},
      Range::between(0.0, o.end_time, "s (within [0, time.end_time])"));
  o.times = {0.0};
  const int n = int(std::floor(o.end_time / interval + 1e-9));
  for (int i = 1; i <= n; ++i)
    o.times.push_back(i * interval);
  o.times.insert(o.times.end(), extra.begin(), extra.end());
  o.times.push_back(o.end_time);
  std::sort(o.times.begin(), o.times.end());
  // Merge times closer than a millionth of the run.
  std::vector<double> merged;
  for (double t : o.times)
    if (merged.empty() or t - merged.back() > 1e-6 * o.end_time)
      merged.push_back(t);
  o.times = merged;

  o.depths = s.numbers("output.depths", std::vector<double>{},
                       Range::between(0.0, p.layer_thickness,
                                      "m (within the layer, 0 <= z <= H)"));
  o.xdmf = s.flag("output.xdmf", true);
  o.plots = s.flag("output.plots", true);
  return o;
}

} // namespace liquepipe::io
