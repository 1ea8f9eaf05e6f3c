#include "scene/PipelineScene.h"

#include "scene/ConsolidationScene.h"

#include "scene/CaseFiles.h"

#include <cmath>
#include <sstream>

#include <fmt/format.h>

namespace liquepipe::io
{

namespace
{
namespace fs = std::filesystem;

std::string toml_text(const toml::table& t)
{
  std::ostringstream out;
  out << t;
  return out.str();
}

/// [beam.<end>]: a support at s = position.
beam::Support read_support(Scene& s, const std::string& table, double position)
{
  beam::Support b;
  b.name = table;
  b.position = position;
  const std::string kind
      = s.choice(table + ".kind", std::nullopt, {"clamped", "pinned", "spring", "free"});
  b.kind = kind == "clamped"  ? beam::SupportKind::clamped
           : kind == "pinned" ? beam::SupportKind::pinned
           : kind == "spring" ? beam::SupportKind::spring
                              : beam::SupportKind::free;
  if (b.kind == beam::SupportKind::spring)
  {
    b.stiffness = s.number(table + ".stiffness", 0.0, Range::at_least(0.0, "N/m"));
    b.rotational_stiffness
        = s.number(table + ".rotational_stiffness", 0.0, Range::at_least(0.0, "N m/rad"));
  }
  return b;
}
/// The beam's node count bounded before the beam is made (beam::Beam
/// refuses it too, but cannot name the scene's keys): it follows from
/// beam.elements_per_interval, the stations (beam.station_count or
/// beam.stations) and, on the zone's foundations, from
/// zone.foundation_stiffness through the refinement rule (elements of at
/// most 0.25/lambda, lambda = (k/4EI)^(1/4)). The key named is the one that
/// sets most of the nodes.
void bound_beam_nodes(Scene& s, const beam::BeamParameters& b,
                      const std::vector<double>& stations)
{
  const beam::BeamNodeCount c = beam::count_beam_nodes(b, stations);
  if (c.nodes <= beam::max_beam_nodes)
    return;
  const std::string station_key = s.has("beam.stations") ? "beam.stations" : "beam.station_count";
  std::string what = fmt::format(
      "the beam would have {:.0f} FE nodes, more than the {:.0f} a beam may have (every output "
      "time writes every node; a finer beam resolves nothing a pipeline needs): {} interval(s) "
      "between its points of interest (its ends, the {} stations of {}, the supports, the "
      "zone's ends) of beam.elements_per_interval = {} elements or more",
      c.nodes, beam::max_beam_nodes, c.intervals, stations.size(), station_key,
      b.elements_per_interval);
  const bool foundation = c.foundation_nodes > 0.5 * c.nodes;
  if (c.foundation_nodes > 0)
    what += fmt::format(
        "; {:.0f} of them on the zone's foundations, whose elements are at most 0.25/lambda = "
        "{:.3g} m (lambda = (k/4EI)^(1/4), k = zone.foundation_stiffness = {:g} N/m^2, EI = "
        "beam.bending_stiffness = {:g} N m^2)",
        c.foundation_nodes, c.foundation_element, b.foundations.front().stiffness,
        b.bending_stiffness);
  what += foundation ? ": lower zone.foundation_stiffness (soil springs are ~1e5-1e8 N/m^2)"
                     : fmt::format(": lower beam.elements_per_interval or {}", station_key);
  const std::string key = foundation                             ? "zone.foundation_stiffness"
                          : s.has("beam.elements_per_interval") ? "beam.elements_per_interval"
                                                                 : station_key;
  s.fail(key, what);
}

/// sections.scene: the base scene of the sections (`base`, its TOML), read
/// as a `run` scene (returned: its pipe gives the beam's defaults).
RunSpec read_section_base(Scene& s, const fs::path& file, PipelineSpec& p, toml::table& base)
{
  p.section_scene = relative_to(file, s.text("sections.scene", std::nullopt));
  std::error_code ec;
  if (!fs::is_regular_file(p.section_scene, ec))
    s.fail("sections.scene",
           fmt::format("the sections' scene '{}' {}: give a `run` scene file, its path "
                       "relative to the folder of {} or absolute",
                       p.section_scene.string(),
                       fs::exists(p.section_scene, ec) ? "is not a file (a directory?)"
                                                       : "does not exist",
                       file.string()));
  try
  {
    base = read_toml(p.section_scene);
    Scene b = Scene::from_string(toml_text(base), p.section_scene.string());
    read_scene_name(b);
    return read_run(b);
  }
  catch (const std::exception& e)
  {
    s.fail("sections.scene", std::string("the sections' scene is refused: ") + e.what());
  }
}

/// [zone] (a liquefied stretch: the sections' loads on it, Winkler
/// foundations outside) and the stations (beam.stations, or
/// beam.station_count at the midpoints of equal strips of the zone).
void read_zone_and_stations(Scene& s, PipelineSpec& p)
{
  beam::BeamParameters& b = p.beam;
  // [zone]: a liquefied stretch between soil that did not liquefy. The
  // sections' loads act on it alone; outside it the soil holds the pipe as
  // a Winkler foundation (e.g. the uplift spring of a pipeline code).
  double zone_a = 0, zone_b = b.length;
  if (s.has("zone.from") or s.has("zone.to"))
  {
    zone_a = s.number("zone.from", std::nullopt,
                      Range{0.0, b.length, true, false, "m (in [0, beam.length))"});
    zone_b = s.number("zone.to", std::nullopt,
                      Range{zone_a, b.length, false, true, "m (in (zone.from, beam.length])"});
    b.load_start = zone_a;
    b.load_end = zone_b;
    const double k = s.number("zone.foundation_stiffness", std::nullopt,
                              Range::at_least(0.0, "N/m^2 (the soil outside the zone)"));
    if (zone_a > 0)
      b.foundations.push_back({0.0, zone_a, k, "zone.foundation_stiffness on [0, zone.from]"});
    if (zone_b < b.length)
      b.foundations.push_back(
          {zone_b, b.length, k, "zone.foundation_stiffness on [zone.to, beam.length]"});
  }

  // Stations: given, or N at the midpoints of N equal strips (of the zone).
  if (s.has("beam.stations"))
  {
    p.stations = s.numbers("beam.stations", std::nullopt,
                           Range::between(zone_a, zone_b,
                                          s.has("zone.from")
                                              ? "m (in the liquefied zone [zone.from, zone.to])"
                                              : "m (in [0, beam.length])"));
    if (p.stations.empty())
      s.fail("beam.stations", "needs at least one station");
    for (std::size_t i = 1; i < p.stations.size(); ++i)
      if (!(p.stations[i] > p.stations[i - 1]))
        s.fail("beam.stations",
               fmt::format("must be strictly increasing (station {} at {:g} m follows {:g} m)",
                           i + 1, p.stations[i], p.stations[i - 1]));
  }
  else
  {
    const auto n = s.integer("beam.station_count", 8, Range::between(1, 4096));
    for (std::int64_t i = 0; i < n; ++i)
      p.stations.push_back(zone_a + (double(i) + 0.5) * (zone_b - zone_a) / double(n));
  }
}

/// The sections: the base scene with [sections.set] (`common`) and each
/// station's [sections.vary] values, each read and checked as a `run` scene.
void build_sections(const fs::path& file, PipelineSpec& p, toml::table& base,
                    toml::table& vary, const toml::table& common)
{
  const std::size_t N = p.stations.size();
  const beam::BeamParameters& b = p.beam;
  for (auto&& [k, v] : common)
  {
    const std::string key(k.str());
    require_dotted(file, "sections.set.\"" + key + "\"", key, "solver.newton_rtol");
    set_key(base, key, v);
  }
  for (auto&& [k, v] : vary)
  {
    const std::string key(k.str());
    const std::string where = "sections.vary.\"" + key + "\"";
    require_dotted(file, where, key, "rheology.viscosity_liquefied");
    const toml::array* values = v.as_array();
    if (!values or values->size() != N)
      refuse(file, where,
             fmt::format("needs a list of one value per station ({} stations){}", N,
                         values ? fmt::format(", not {}", values->size()) : std::string()));
    p.varied.push_back(key);
  }
  for (std::size_t i = 0; i < N; ++i)
  {
    toml::table section = base;
    std::string note;
    for (const auto& key : p.varied)
    {
      const toml::node& value = *(*vary[key].as_array()).get(i);
      set_key(section, key, value);
      std::ostringstream text;
      value.visit([&](auto&& n) { text << n; });
      note += fmt::format(", {} = {}", key, text.str());
    }
    const std::string name
        = fmt::format("{} (section {} at s = {:g} m{})", p.section_scene.string(), i + 1,
                      p.stations[i], note);
    try
    {
      Scene sc = Scene::from_string(toml_text(section), name);
      read_scene_name(sc);
      RunSpec r = read_run(sc);
      sc.check_no_unknown_keys();
      auto refuse_section = [&](const std::string& what)
      { throw SceneError(fmt::format("{}: {}", name, what)); };
      if (std::abs(r.pipe.outer_diameter - b.outer_diameter) > 1e-12)
        refuse_section(fmt::format("pipe_diameter = {:g} m: every section needs the first's, "
                                   "{:g} m (the beam has one cross-section)",
                                   r.pipe.outer_diameter, b.outer_diameter));
      if (r.interaction.pipe_motion.prescribed(1))
        refuse_section("motion.y is prescribed: a section's pipe moves with the beam (free)");
      if (!r.tank.half and r.interaction.pipe_motion.prescribed(0)
          and !r.interaction.pipe_motion.velocity[0].is_rest())
        refuse_section("motion.x moves: the beam moves vertically only");
      for (int c = 0; c < 2; ++c)
        if (r.interaction.initial_displacement[c] != 0 or r.interaction.initial_velocity[c] != 0)
          refuse_section("initial.displacement and initial.velocity must be 0: the beam starts "
                         "straight and at rest");
      p.sections.push_back(std::move(r));
      p.section_texts.push_back(sc.resolved_text());
    }
    catch (const SceneError& e)
    {
      throw SceneError(fmt::format("{}: section {} refused: {}", file.string(), i + 1, e.what()));
    }
    catch (const std::exception& e)
    {
      throw SceneError(fmt::format("{}: section {} refused: {}: {}", file.string(), i + 1, name,
                                   e.what()));
    }
  }
}

/// [beam]: Euler-Bernoulli, its defaults from the sections' [pipe] (`first`,
/// Table 1); its supports, the zone and the stations, checked and bounded.
void read_beam(Scene& s, const fs::path& file, PipelineSpec& p, const RunSpec& first)
{
  beam::BeamParameters& b = p.beam;
  b.length = s.number("beam.length", first.pipe.length, Range::positive("m"));
  b.bending_stiffness
      = s.number("beam.bending_stiffness", first.pipe.youngs_modulus * first.pipe.second_moment,
                 Range::positive("N m^2 (default: E I of the sections' [pipe])"));
  b.mass_per_length
      = s.number("beam.mass_per_length", first.pipe.inertial_mass(),
                 Range::at_least(0.0, "kg/m (default: the sections' pipe and contents)"));
  b.outer_diameter = first.pipe.outer_diameter;
  b.elements_per_interval
      = int(s.integer("beam.elements_per_interval", 4, Range::between(1, 64)));
  b.supports.push_back(read_support(s, "beam.left", 0.0));
  b.supports.push_back(read_support(s, "beam.right", b.length));
  if (s.has("beam.intermediate.positions"))
  {
    const auto at = s.numbers("beam.intermediate.positions", std::nullopt,
                              Range{0.0, b.length, false, false, "m (inside (0, beam.length))"});
    for (std::size_t k = 0; k < at.size(); ++k)
    {
      beam::Support sup = read_support(s, "beam.intermediate", at[k]);
      sup.name = fmt::format("beam.intermediate.positions[{}]", k);
      b.supports.push_back(sup);
    }
  }

  read_zone_and_stations(s, p);
  try
  {
    b.validate();
  }
  catch (const std::invalid_argument& e)
  {
    std::string supports, what = e.what();
    for (const auto& sup : b.supports)
      supports += fmt::format("{}{} = \"{}\" at s = {:g} m", supports.empty() ? "" : ", ",
                              sup.name, beam::support_kind_name(sup.kind), sup.position);
    if (what.rfind("beam: ", 0) == 0)
      what = what.substr(6);
    throw SceneError(fmt::format("{}: [beam] with supports {}: {}", file.string(), supports, what));
  }
  bound_beam_nodes(s, b, p.stations);
}

/// [time], [coupling]: defaults from the sections' scene (`first`); the
/// work bounded.
void read_time_and_coupling(Scene& s, PipelineSpec& p, const RunSpec& first)
{
  pipeline::PipelineParameters& q = p.parameters;
  const InteractionParameters& ip = first.interaction;
  q.end_time = s.number("time.end_time", ip.end_time, Range::positive("s"));
  q.initial_step = s.number("time.initial_step", ip.initial_step, Range::positive("s"));
  q.min_step = s.number("time.min_step", std::min(ip.min_step, q.initial_step),
                        Range{0.0, q.initial_step, false, true, "s (<= time.initial_step)"});
  q.max_step = s.number("time.max_step", std::max(ip.max_step, q.initial_step),
                        Range::at_least(q.initial_step, "s (>= time.initial_step)"));
  q.fixed_step = s.number("time.fixed_step", 0.0, Range::at_least(0.0, "s (0: adaptive)"));
  q.displacement_tolerance = s.number("time.displacement_tolerance", ip.displacement_tolerance,
                                      Range::positive("m"));
  q.max_step_growth = s.number("time.max_step_growth", ip.max_step_growth,
                               Range{1.0, 10.0, false, true, ""});
  q.max_step_failures
      = int(s.integer("time.max_step_failures", ip.max_step_failures, Range::between(1, 100)));
  q.coupling_tolerance = s.number("coupling.tolerance", q.coupling_tolerance,
                                  Range{0.0, 0.1, false, true, ""});
  q.coupling_max_iterations = int(
      s.integer("coupling.max_iterations", q.coupling_max_iterations, Range::between(1, 1000)));
  q.velocity_floor = s.number("coupling.velocity_floor", ip.arrest_speed,
                              Range::positive("m/s (default: the sections' arrest speed)"));
  q.tangent_probe = s.number("coupling.tangent_probe", q.tangent_probe, Range::positive("m/s"));

  // Bounded work (as `run`): at least end_time / max_step steps.
  {
    const bool fixed = q.fixed_step > 0;
    const double steps = q.end_time / (fixed ? q.fixed_step : q.max_step);
    if (steps > 1e6)
      s.fail("time.end_time",
             fmt::format("needs at least time.end_time / time.{} = {:.3g} steps; at most 1e6 in "
                         "one run (raise time.{} = {:g} s or lower time.end_time)",
                         fixed ? "fixed_step" : "max_step", steps,
                         fixed ? "fixed_step" : "max_step", fixed ? q.fixed_step : q.max_step));
  }
}

/// [output]: its defaults from the sections' scene (`first`) and the stations.
void read_pipeline_output(Scene& s, PipelineSpec& p, const RunSpec& first)
{
  const beam::BeamParameters& b = p.beam;
  const pipeline::PipelineParameters& q = p.parameters;
  PipelineOutput& o = p.output;
  o.interval = s.number("output.interval", first.output.interval, Range::positive("s"));
  if (q.end_time / o.interval > io::ConsolidationOutput::max_outputs)
    s.fail("output.interval",
           fmt::format("time.end_time / output.interval = {:.3g} output times; at most {} "
                       "(output.interval >= {:.3g} s for time.end_time = {:g} s)",
                       q.end_time / o.interval, io::ConsolidationOutput::max_outputs,
                       q.end_time / io::ConsolidationOutput::max_outputs, q.end_time));
  o.xdmf = s.flag("output.xdmf", true);
  o.plot_stations = s.numbers("output.plot_stations", p.stations,
                              Range::between(0.0, b.length, "m (in [0, beam.length])"));
  o.plot_times = s.numbers("output.plot_times", std::vector<double>{},
                           Range::between(0.0, q.end_time, "s (in [0, time.end_time])"));
  o.strain_limit = s.number("output.strain_limit", 0.0,
                            Range::between(0.0, 0.1, "(0: none; 0.002-0.005 typical)"));
  o.strain_limit_source = s.text("output.strain_limit_source", "");
}

} // namespace

PipelineSpec read_pipeline(const fs::path& file)
{
  toml::table t = read_toml(file);
  // [sections.vary] holds scene keys of the sections (one value per
  // station): read apart from the pipeline's own keys.
  // [sections.set] scene keys set in every section: both apart.
  toml::table vary, common;
  if (auto* sections = t["sections"].as_table())
  {
    if (auto* v = (*sections)["vary"].as_table())
    {
      vary = *v;
      sections->erase("vary");
    }
    if (auto* v = (*sections)["set"].as_table())
    {
      common = *v;
      sections->erase("set");
    }
  }
  Scene s = Scene::from_string(toml_text(t), file.string());
  PipelineSpec p;
  p.file = file;
  p.name = read_scene_name(s);

  // The base scene of the sections: its pipe gives the beam's defaults.
  toml::table base;
  const RunSpec first = read_section_base(s, file, p, base);

  read_beam(s, file, p, first);
  read_time_and_coupling(s, p, first);
  read_pipeline_output(s, p, first);
  s.check_no_unknown_keys();

  build_sections(file, p, base, vary, common);
  p.resolved = s.resolved_text();
  if (!common.empty())
    p.resolved += "\n[sections.set]\n" + toml_text(common) + "\n";
  if (!vary.empty())
    p.resolved += "\n[sections.vary]\n" + toml_text(vary) + "\n";
  return p;
}

} // namespace liquepipe::io
