#include "scene/RunScene.h"

#include "scene/PlaneConsolidationScene.h"

#include "scene/ConsolidationScene.h"
#include "scene/FlowScene.h"

#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace liquepipe::io
{

EnhancedBinghamParameters read_rheology_parameters(Scene& s, const std::string& prefix,
                                                   EnhancedBinghamParameters h)
{
  // [rheology]: Eqs. (4)-(7), defaults Table 3 (pipe flotation), or a
  // zone's [<zone>.rheology] with the base's values as defaults.
  const std::string r = prefix + "rheology.";
  h.yield_stress_liquefied = s.number(r + "yield_stress_liquefied", h.yield_stress_liquefied,
                                      Range::between(0.0, 1e9, "Pa"));
  h.viscosity_liquefied = s.number(r + "viscosity_liquefied", h.viscosity_liquefied,
                                   Range{0.0, 1e12, false, true, "Pa s"});
  h.yield_stress_gain = s.number(r + "yield_stress_gain", h.yield_stress_gain,
                                 Range::between(0.0, 10.0));
  h.viscosity_gain = s.number(r + "viscosity_gain", h.viscosity_gain,
                              Range::between(0.0, 1e6, "Pa s/Pa"));
  return h;
}

namespace
{
/// [trench] of a plane scene: a trapezoidal trench around the pipe, its
/// outline a mesh curve, with its own soil ([trench.soil], .permeability,
/// .stiffness: the base soil's values by default), r_u,0 and rheology.
void read_trench(Scene& s, RunSpec& r)
{
  meshing::Trench& t = r.tank.trench;
  const Range width = Range::positive("m");
  t.top_width = s.number("trench.top_width", std::nullopt, width);
  t.bottom_width = s.number("trench.bottom_width", std::nullopt,
                            Range{0.0, t.top_width, false, true, "m (<= trench.top_width)"});
  t.depth = s.number("trench.depth", std::nullopt,
                     Range{0.0, r.tank.height, false, false, "m (< domain.height)"});
  t.size = s.number("trench.size", 0.0,
                    Range{0.0, r.tank.far_size, true, true,
                          "m (<= domain.far_size; 0: max(pipe element, far_size/3))"});
  t.centre_x = r.tank.half ? r.tank.pipe_x
                           : s.number("trench.centre_x", r.tank.pipe_x,
                                      Range::between(0.0, r.tank.width, "m"));
  try
  {
    meshing::validate(r.tank);
  }
  catch (const std::invalid_argument& e)
  {
    // Name the key the message is about (the first it names).
    const std::string what = e.what();
    std::string key = "trench.top_width";
    std::size_t first = std::string::npos;
    // (the mesh-size bound names trench.size first where the outline sets
    // most cells, else the domain's sizes)
    const std::string message = scene_keys(what);
    for (const char* k : {"trench.depth", "trench.bottom_width", "trench.top_width",
                          "trench.size", "domain.far_size"})
      if (const auto at = message.find(k); at < first)
        first = at, key = k;
    s.fail(key, (key.rfind("trench.", 0) == 0 ? "(with the other trench.* keys): " : "")
                    + message);
  }
  SoilZone zone;
  zone.name = "trench";
  zone.polygon = t.polygon(r.tank.height);
  zone.soil = read_zone_soil(s, "trench.", r.soil.consolidation);
  r.soil.plane.zones = {zone};
  r.soil.plane.zone_rheology = {read_rheology_parameters(s, "trench.", r.rheology)};
}
} // namespace

namespace
{
void read_rheology(Scene& s, RunSpec& r) { r.rheology = read_rheology_parameters(s); }

void read_motion(Scene& s, RunSpec& r)
{
  auto& it = r.interaction;
  auto& m = r.interaction.pipe_motion;
  // [motion]: free (Eq. 9) or prescribed (a velocity table) per component.
  {
    const char* names[] = {"x", "y"};
    for (int i = 0; i < 2; ++i)
    {
      const std::string key = std::string("motion.") + names[i];
      const bool held = i == 0 and r.tank.half;
      m.policy[i] = s.choice(key, held ? "prescribed" : "free", {"free", "prescribed"})
                            == "free"
                        ? MotionPolicy::free
                        : MotionPolicy::prescribed;
      if (held and !m.prescribed(0))
        s.fail(key, "a half_tank allows vertical motion only: x must be "
                    "\"prescribed\" (at rest); use domain.kind = \"tank\"");
    }
    // (A half tank's x is held at rest without a table.)
    if (m.prescribed(1) or (m.prescribed(0) and !r.tank.half) or s.has("motion.time"))
    {
      VelocityHistory h;
      h.time = s.numbers("motion.time", std::vector<double>{0.0},
                         Range::at_least(0.0, "s"));
      try
      {
        VelocityHistory probe{h.time, std::vector<double>(h.time.size(), 0.0)};
        probe.validate();
      }
      catch (const std::invalid_argument& e)
      {
        s.fail("motion.time", e.what());
      }
      for (int i = 0; i < 2; ++i)
      {
        if (!m.prescribed(i))
          continue;
        const std::string key = std::string("motion.velocity_") + names[i];
        h.velocity = s.numbers(key, std::vector<double>(h.time.size(), 0.0),
                               Range::between(-10.0, 10.0, "m/s"));
        if (h.velocity.size() != h.time.size())
          s.fail(key, "needs one velocity per entry of motion.time ("
                          + std::to_string(h.time.size()) + ")");
        if (i == 0 and r.tank.half and !h.is_rest())
          s.fail(key, "must be 0 on a half_tank (vertical motion only)");
        m.velocity[i] = h;
      }
    }
    const std::string frame = s.choice("motion.frame", "ale", {"ale", "fixed_mesh"});
    it.mesh_policy.frame = frame == "ale" ? MeshFrame::ale : MeshFrame::fixed_mesh;
    if (it.mesh_policy.frame == MeshFrame::fixed_mesh
        and !(m.prescribed(1) and m.velocity[1].is_rest()))
      s.fail("motion.frame",
             "\"fixed_mesh\" needs the pipe at constant depth (the rheology "
             "varies with depth): set motion.y = \"prescribed\" with zero "
             "velocity, or use \"ale\"");
  }
}

/// The free components and why, for messages: "x (motion.x is not given:
/// \"free\" is the default)".
std::string free_components(const Scene& s, const PipeMotionParameters& m)
{
  std::vector<std::string> parts;
  for (int i = 0; i < 2; ++i)
  {
    if (m.prescribed(i))
      continue;
    const std::string key = std::string("motion.") + "xy"[i];
    parts.push_back(std::string(1, "xy"[i])
                    + (s.has(key) ? " (" + key + " = \"free\")"
                                  : " (" + key + " is not given: \"free\" is the default)"));
  }
  return fmt::format("{}", fmt::join(parts, " and "));
}

/// The prescribed components and their velocity tables, for messages.
std::string prescribed_components(const Scene& s, const PipeMotionParameters& m)
{
  std::vector<std::string> parts;
  for (int i = 0; i < 2; ++i)
  {
    if (!m.prescribed(i))
      continue;
    const std::string key = std::string("motion.velocity_") + "xy"[i];
    parts.push_back(std::string(1, "xy"[i]) + " is prescribed"
                    + (s.has(key) ? " with zero velocity" : " and " + key + " is not given"));
  }
  return parts.empty() ? "every component is free" : fmt::format("{}", fmt::join(parts, ", "));
}

void read_pipe(Scene& s, RunSpec& r)
{
  auto& m = r.interaction.pipe_motion;
  // [pipe]: Table 1 (mass and spring enter only free components).
  auto& p = r.pipe;
  p.outer_diameter = r.tank.pipe_diameter;
  const double full_section = M_PI * p.outer_diameter * p.outer_diameter / 4;
  // The weight enters Eq. (9) of a free component: name the motion keys
  // that made it free, as a missing or misspelt motion.x leaves x free.
  if (m.any_free() and !s.has("pipe.wall_area"))
    s.fail("pipe.wall_area",
           fmt::format("needed, as the pipe is free in {} and its weight enters Eq. (9): "
                       "give 0 < wall_area <= {:.6g} m^2 (pi D^2/4), or prescribe that "
                       "motion (motion.x, motion.y = \"prescribed\")",
                       free_components(s, m), full_section));
  if (m.any_free() or s.has("pipe.wall_area"))
    p.wall_area = s.number("pipe.wall_area", std::nullopt,
                           Range{0.0, full_section, false, true, "m^2 (<= pi D^2/4)"});
  else
    p.wall_area = full_section; // not used: every component is prescribed
  if (!m.any_free())
    for (const char* key : {"pipe.stiffness", "pipe.no_soil_equilibrium"})
      if (s.has(key))
        s.fail(key, "the pipe motion is prescribed in x and y (motion.x, "
                    "motion.y): a prescribed component takes no spring (its "
                    "fluid force is the result); remove this key or make a "
                    "component \"free\"");
  // Mass and structure matter for free components only; with every
  // component prescribed they are read only where the scene gives them.
  auto pipe_number = [&](const std::string& key, double fallback, const Range& range)
  { return m.any_free() or s.has(key) ? s.number(key, fallback, range) : fallback; };
  p.density = pipe_number("pipe.density", p.density, Range::at_least(0.0, "kg/m^3"));
  p.contents_density = pipe_number("pipe.contents_density", p.contents_density,
                                   Range::at_least(0.0, "kg/m^3"));
  if (s.has("pipe.stiffness") and !s.has("pipe.no_soil_equilibrium"))
    p.stiffness = s.number("pipe.stiffness", std::nullopt,
                           Range::at_least(0.0, "N/m^2 (omit it: from E, I, L)"));
  p.youngs_modulus = pipe_number("pipe.youngs_modulus", p.youngs_modulus,
                                 Range::positive("Pa"));
  p.second_moment = pipe_number("pipe.second_moment", p.second_moment,
                                Range::positive("m^4"));
  p.length = pipe_number("pipe.length", p.length, Range::positive("m"));
  p.mass_factor = pipe_number("pipe.mass_factor", p.mass_factor,
                              Range::between(0.0, 1e6));
  p.gravity = r.flow.gravity;
  // Or K from a prescribed no-soil equilibrium (the paper's Figs. 7-9 give
  // one per pipe that Table 1 does not reproduce, see demos/flotation/README).
  if (s.has("pipe.no_soil_equilibrium"))
  {
    if (s.has("pipe.stiffness"))
      s.fail("pipe.no_soil_equilibrium",
             "give either pipe.stiffness or pipe.no_soil_equilibrium, not both");
    const double w_eq = s.number("pipe.no_soil_equilibrium", std::nullopt,
                                 Range{0.0, 10.0, false, true, "m"});
    const double buoyancy
        = hydrostatic_force(r.flow.density, p.outer_diameter, r.flow.gravity)[1];
    const double net = p.net_upward_force(r.flow.density);
    // Name the key that makes the pipe sink: a weightless soil first.
    if (!(r.flow.density > 0))
      s.fail("fluid.density",
             "gives no buoyancy, but pipe.no_soil_equilibrium needs a buoyant pipe "
             "(soil density > 0 kg/m3, e.g. 1875.6 for 18.4 kN/m3); or give "
             "pipe.stiffness instead");
    if (!(net > 0))
      s.fail("pipe.no_soil_equilibrium",
             "needs a buoyant pipe (buoyancy > weight); here the buoyancy is "
             + std::to_string(buoyancy) + " N/m (fluid.density, domain.pipe_diameter) "
             "and the weight " + std::to_string(-p.weight()[1])
             + " N/m (pipe.density, pipe.contents_density, pipe.wall_area)");
    p.stiffness = p.stiffness_for_equilibrium(w_eq, r.flow.density);
    p.stiffness_equilibrium = w_eq;
  }
}

void read_consolidation_part(Scene& s, RunSpec& r)
{
  auto& it = r.interaction;
  // [consolidation] and the re-consolidation tables.
  if (s.flag("consolidation.enabled", true))
  {
    // The plane model on the flow mesh: u_e(x, y, t) carried with the
    // sand, tau_y and eta from the local p' (MovingPlaneConsolidation).
    if (read_consolidation_model(s) == "plane")
    {
      std::vector<std::pair<std::string, std::string>> kinds;
      r.soil.model = SoilModelKind::plane;
      r.soil.plane = PlaneSoilParameters{read_drainage(s, kinds)};
    }
    else
    {
      r.soil.model = SoilModelKind::column;
      refuse_plane_keys(s);
    }
    r.soil.consolidation = read_consolidation_parameters(s);
    if (std::abs(r.soil.consolidation.layer_thickness - r.tank.height)
        > 1e-9 * r.tank.height)
      s.fail("soil.layer_thickness",
             "must equal domain.height = " + std::to_string(r.tank.height)
                 + " m (the flow domain is the liquefied layer)");
    // (Beyond the end of the re-consolidation p' is final: no cost.)
    it.consolidation_start = s.number("consolidation.start_time", 0.0,
                                      Range::between(0.0, 1e12, "s"));
    const bool plane = r.soil.model == SoilModelKind::plane;
    if (plane and s.has("trench"))
      read_trench(s, r);
    // The fixed-mesh reduced model assumes a p' that depends on depth only;
    // the plane model's u_e moves with the sand and needs the ALE mesh.
    if (plane and r.interaction.mesh_policy.frame == MeshFrame::fixed_mesh)
      s.fail("motion.frame", "= \"fixed_mesh\": the plane re-consolidation carries u_e with "
                             "the sand around the moving pipe, which the fixed-mesh reduced "
                             "model (p' by depth only) cannot; use motion.frame = \"ale\"");
  }
  else
  {
    // Switched off in one line: the re-consolidation's tables may stay in
    // the scene, unused (run.cpp warns once, naming them). A trench is
    // more than soil (a zone with its own rheology, which only the plane
    // model places): without it the flow would not see the trench at all.
    for (const char* key : {"trench.top_width", "trench.bottom_width", "trench.depth"})
      if (s.has(key))
        s.fail(key, "[trench] is a soil zone of the plane re-consolidation (its own soil, "
                    "r_u,0 and rheology), which is off here (consolidation.enabled = false): "
                    "without it the trench's rheology would not be used. Set "
                    "consolidation.enabled = true with consolidation.model = \"plane\", or "
                    "remove [trench]");
    r.ignored_keys = s.ignore({"consolidation", "soil", "permeability", "stiffness",
                               "consolidation_mesh", "consolidation_time", "drainage",
                               "output.maps"});
  }
}

void read_initial(Scene& s, RunSpec& r)
{
  auto& it = r.interaction;
  auto& m = r.interaction.pipe_motion;
  // [initial]: Appendix II's corrected start is not known in detail.
  auto vec2 = [&](const std::string& key, std::array<double, 2> fallback)
  {
    auto v = s.numbers(key, std::vector<double>{fallback[0], fallback[1]},
                       Range{-10.0, 10.0, true, true, "m or m/s"});
    if (v.size() != 2)
      s.fail(key, "must have 2 components [x, y]");
    if (r.tank.half and v[0] != 0)
      s.fail(key, "the x component must be 0 on a half_tank (vertical motion only)");
    return std::array<double, 2>{v[0], v[1]};
  };
  it.initial_displacement = vec2("initial.displacement", {0, 0});
  // A prescribed component starts at its table's first velocity: the
  // default (0 for a free one); a value the scene gives must agree.
  std::array<double, 2> v0 = {0, 0};
  for (int i = 0; i < 2; ++i)
    if (m.prescribed(i))
      v0[i] = m.velocity[i].at(0);
  const bool given = s.has("initial.velocity");
  it.initial_velocity = vec2("initial.velocity", v0);
  for (int i = 0; i < 2; ++i)
    if (given and m.prescribed(i) and it.initial_velocity[i] != v0[i])
      s.fail("initial.velocity",
             fmt::format("component {0} is prescribed: its initial velocity is the first entry "
                         "of motion.velocity_{0} ({1:g} m/s at t = 0): give {1:g} there, or "
                         "leave initial.velocity out",
                         i ? "y" : "x", v0[i]));
  it.initial_elevation_shift = s.number("initial.elevation_shift", 0.0,
                                        Range{-1.0, 1.0, true, true, "m"});
  {
    meshing::TankGeometry g = r.tank;
    g.pipe_x += it.initial_displacement[0];
    g.pipe_y += it.initial_displacement[1] + it.initial_elevation_shift;
    try
    {
      meshing::validate(g);
    }
    catch (const std::invalid_argument& e)
    {
      s.fail(it.initial_elevation_shift != 0 ? "initial.elevation_shift"
                                             : "initial.displacement",
             fmt::format("starts the pipe at ({:g}, {:g}) m (domain.pipe_x/pipe_y + "
                         "initial.displacement + initial.elevation_shift), out of the "
                         "tank: {}",
                         g.pipe_x, g.pipe_y, scene_keys(e.what())));
    }
  }
}

void read_time(Scene& s, RunSpec& r)
{
  auto& it = r.interaction;
  auto& m = r.interaction.pipe_motion;
  // [time]
  it.end_time = s.number("time.end_time", it.end_time, Range::positive("s"));
  it.initial_step = s.number("time.initial_step", it.initial_step,
                             Range::positive("s"));
  it.max_step = s.number("time.max_step", it.max_step,
                         Range::at_least(it.initial_step, "s (>= initial_step)"));
  it.min_step = s.number("time.min_step", std::min(it.min_step, it.initial_step),
                         Range{0.0, it.initial_step, false, true, "s (<= initial_step)"});
  it.fixed_step = s.number("time.fixed_step", 0.0,
                           Range::at_least(0.0, "s (0 = adaptive)"));
  it.displacement_tolerance = s.number("time.displacement_tolerance",
                                       it.displacement_tolerance,
                                       Range::positive("m"));
  // Bounded work: a run takes at least end_time / max_step steps.
  {
    const bool fixed = it.fixed_step > 0;
    const double steps = it.end_time / (fixed ? it.fixed_step : it.max_step);
    if (steps > 1e6)
      s.fail("time.end_time",
             fmt::format("needs at least time.end_time / time.{} = {:.3g} steps; at most "
                         "1e6 in one run (raise time.{} = {:g} s or lower time.end_time; "
                         "a run continues with --restart)",
                         fixed ? "fixed_step" : "max_step", steps,
                         fixed ? "fixed_step" : "max_step",
                         fixed ? it.fixed_step : it.max_step));
  }
  it.time_order = int(s.integer("time.order", it.time_order, Range::between(1, 2)));
  it.arrest_speed = s.number("time.arrest_speed", it.arrest_speed,
                             Range::positive("m/s"));
  it.max_step_failures = int(s.integer("time.max_step_failures",
                                       it.max_step_failures, Range::between(1, 100)));
  if (!m.prescribed_motion())
    for (const char* key : {"time.rheology_change", "time.travel_per_step"})
      if (s.has(key))
        s.fail(key, fmt::format(
                        "limits the steps of a prescribed motion, but no component moves "
                        "at a prescribed velocity ({}): give the velocity table "
                        "(motion.velocity_x or motion.velocity_y, one entry per motion.time) "
                        "or remove this key",
                        prescribed_components(s, m)));
  if (m.prescribed_motion())
  {
    it.rheology_change = s.number("time.rheology_change", it.rheology_change,
                                  Range{0.0, 1.0, false, true, ""});
    if (it.mesh_policy.frame == MeshFrame::ale)
      it.travel_per_step = s.number("time.travel_per_step", it.travel_per_step,
                                    Range{0.0, 100.0, false, true,
                                          "pipe element sizes"});
  }
}

void check_travel(Scene& s, RunSpec& r)
{
  auto& it = r.interaction;
  auto& m = r.interaction.pipe_motion;
  // A prescribed motion must keep the pipe inside the tank (a moving mesh;
  // on a fixed mesh the tank is a window that travels with the pipe).
  if (it.mesh_policy.frame == MeshFrame::ale)
    for (int i = 0; i < 2; ++i)
    {
      if (!m.prescribed(i) or m.velocity[i].is_rest())
        continue;
      const auto range = m.velocity[i].travel_range(it.end_time);
      for (double w : range)
      {
        meshing::TankGeometry g = r.tank;
        (i ? g.pipe_y : g.pipe_x)
            += w + it.initial_displacement[i] + (i ? it.initial_elevation_shift : 0.0);
        try
        {
          meshing::validate(g);
        }
        catch (const std::invalid_argument& e)
        {
          s.fail(std::string("motion.velocity_") + (i ? "y" : "x"),
                 fmt::format("moves the pipe by {:g} m by t = {:g} s "
                             "(time.end_time), out of the tank: {}",
                             w, it.end_time, scene_keys(e.what())));
        }
      }
    }
}

void read_coupling(Scene& s, RunSpec& r)
{
  auto& it = r.interaction;
  // [coupling]
  it.coupling = s.choice("coupling.scheme", "implicit", {"implicit", "staggered"})
                        == "implicit"
                    ? CouplingScheme::implicit
                    : CouplingScheme::staggered;
  it.staggered_max_iterations = int(s.integer(
      "coupling.max_iterations", it.staggered_max_iterations, Range::between(1, 10000)));
  it.staggered_tolerance = s.number("coupling.tolerance", it.staggered_tolerance,
                                    Range{0.0, 1.0, false, false, ""});
  it.staggered_relaxation = s.number("coupling.relaxation", it.staggered_relaxation,
                                     Range{0.0, 1.0, false, true, ""});
}

void read_mesh_motion(Scene& s, RunSpec& r)
{
  auto& it = r.interaction;
  // [mesh_motion]: the ALE extension and the remeshing policy.
  auto& mp = it.mesh_policy;
  if (mp.frame == MeshFrame::ale)
  {
    r.motion.stiffening = s.number("mesh_motion.stiffening", r.motion.stiffening,
                                   Range::between(0.0, 10.0));
    mp.min_quality = s.number("mesh_motion.min_quality", mp.min_quality,
                              Range{0.0, 1.0, true, false, ""});
    mp.remesh_every = int(s.integer("mesh_motion.remesh_every", 0,
                                    Range::between(0, 1e9)));
    mp.max_travel = s.number("mesh_motion.max_travel", 0.0,
                             Range::between(0.0, 1e3, "m (0: quality only)"));
    mp.transfer_state = s.flag("mesh_motion.transfer_state", mp.transfer_state);
    mp.measure_jump = s.flag("mesh_motion.measure_jump", mp.measure_jump);
  }
}

void read_output(Scene& s, RunSpec& r)
{
  // [output]
  r.output.xdmf = s.flag("output.xdmf", true);
  r.output.interval = s.number("output.interval", r.output.interval,
                               Range::positive("s"));
  // (every output time is landed on by a step: bounded as the steps are)
  if (r.interaction.end_time / r.output.interval > io::ConsolidationOutput::max_outputs)
    s.fail("output.interval",
           fmt::format("time.end_time / output.interval = {:.3g} output times; at most {} "
                       "(output.interval >= {:.3g} s for time.end_time = {:g} s)",
                       r.interaction.end_time / r.output.interval,
                       io::ConsolidationOutput::max_outputs,
                       r.interaction.end_time / io::ConsolidationOutput::max_outputs,
                       r.interaction.end_time));
  r.output.plots = s.flag("output.plots", true);
  r.output.checkpoints = s.flag("output.checkpoints", true);
  // maps.csv: the plane re-consolidation's nodal u_e, p', tau_y, eta at the
  // output times (the u_e maps; ParaView has them in fields.xdmf too).
  r.output.maps = r.soil.model == SoilModelKind::plane and s.flag("output.maps", true);
  if (r.soil.model == SoilModelKind::column and s.has("output.maps"))
    s.fail("output.maps", "is an output of the plane re-consolidation (consolidation.model = "
                          "\"plane\"); remove it");
  r.output.progress_interval = s.number("output.progress_interval",
                                        r.output.progress_interval,
                                        Range::at_least(0.0, "s"));
}
} // namespace

std::string ignored_keys_warning(const std::string& file, const RunSpec& r)
{
  if (r.ignored_keys.empty())
    return "";
  std::string keys;
  for (auto& k : r.ignored_keys)
    keys += (keys.empty() ? "" : ", ") + k;
  return fmt::format("{}: consolidation.enabled = false: the re-consolidation is off, so the {} "
                     "key(s) of its tables are ignored: {} (consolidation.enabled = true uses "
                     "them)",
                     file, r.ignored_keys.size(), keys);
}

RunSpec read_run(Scene& s)
{
  RunSpec r;
  const DomainSpec d = read_domain(s);
  if (d.kind == "annulus")
    s.fail("domain.kind", "a coupled run needs a tank or half_tank");
  r.tank = d.tank;
  r.flow = read_flow_parameters(s);
  if (r.flow.newton.formulation != Formulation::primal)
    s.fail("solver.formulation", "coupled runs need \"primal\"");

  read_rheology(s, r);
  read_motion(s, r);
  read_pipe(s, r);
  read_consolidation_part(s, r);
  read_initial(s, r);
  read_time(s, r);
  check_travel(s, r);
  read_coupling(s, r);
  read_mesh_motion(s, r);
  read_output(s, r);
  return r;
}
} // namespace liquepipe::io
