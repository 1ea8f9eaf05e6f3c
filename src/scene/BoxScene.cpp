// liquepipe — reading a 3D box scene (BoxScene.h).
#include "scene/BoxScene.h"
#include "scene/ConsolidationScene.h"
#include "scene/FlowScene.h"
#include "scene/PlaneConsolidationScene.h"
#include "scene/RunScene.h"

#include <cmath>
#include <limits>

#include <toml++/toml.h>

namespace liquepipe::io
{
namespace
{
void read_box_domain(Scene& s, BoxRunSpec& r, double max_cells)
{
  meshing::BoxGeometry& g = r.geometry;
  s.choice("domain.kind", std::nullopt, {"box"});
  const Range length = Range::positive("m");
  g.width = s.number("domain.width", std::nullopt, length);
  g.height = s.number("domain.height", std::nullopt, length);
  g.length = s.number("domain.length", std::nullopt, length);
  g.pipe_diameter = s.number("domain.pipe_diameter", std::nullopt, length);
  g.pipe_x = s.number("domain.pipe_x", g.width / 2, Range::between(0, g.width, "m"));
  g.pipe_y = s.number("domain.pipe_y", std::nullopt, Range::between(0, g.height, "m"));
  g.pipe_length = s.number("domain.pipe_length", g.length, length);
  g.pipe_segments = int(s.integer("domain.pipe_segments", 24, Range::between(8, 1000)));
  g.far_size = s.number("domain.far_size", std::nullopt, length);
  g.grading_distance
      = s.number("domain.grading_distance", 2 * g.pipe_diameter, Range::at_least(0, "m"));
  g.layers = int(s.integer("domain.layers", 0, Range::between(0, 10000)));
  // Symmetry planes: the mid-length plane z = 0 holds for any motion in the
  // cross-section; the vertical plane x = pipe_x for vertical motion only.
  const std::string symmetry
      = s.choice("domain.symmetry", "none", {"none", "mid_length", "vertical", "quarter"});
  g.half_length = symmetry == "mid_length" or symmetry == "quarter";
  g.half_width = symmetry == "vertical" or symmetry == "quarter";
  if (g.half_length and g.spans())
    s.fail("domain.symmetry", "\"" + symmetry
                                  + "\" with a pipe spanning the box (pipe_length = length): the "
                                    "flow does not vary along it; use layers = 1 and no symmetry");
  const std::string walls
      = s.choice("domain.end_walls", g.spans() ? "slip" : "no_slip", {"slip", "no_slip"});
  r.flow.end_walls = walls == "slip" ? EndWalls::slip : EndWalls::no_slip;
  if (g.spans() and r.flow.end_walls == EndWalls::no_slip)
    s.fail("domain.end_walls", "\"no_slip\" with a pipe spanning the box (pipe_length = length = "
                                   + std::to_string(g.length)
                                   + "): the pipe would slide through the wall; use \"slip\" (the "
                                     "plane-strain limit) or a shorter pipe");
  try
  {
    meshing::validate(g, max_cells);
  }
  catch (const std::invalid_argument& e)
  {
    throw SceneError(s.file() + ": " + e.what());
  }
}

void read_box_solver(Scene& s, BoxRunSpec& r)
{
  Flow3DParameters& f = r.flow;
  f.density = s.number("fluid.density", 1876.0, Range::at_least(0, "kg/m^3"));
  const std::vector<double> g = s.numbers("fluid.gravity", std::vector<double>{0.0, -9.81},
                                          Range::between(-100, 100, "m/s^2"));
  if (g.size() != 2 and g.size() != 3)
    s.fail("fluid.gravity", "must have 2 components [g_x, g_y] (or 3 with g_z = 0)");
  if (g.size() == 3 and g[2] != 0)
    s.fail("fluid.gravity", "g_z must be 0: the box's z is the pipe's horizontal axis");
  f.gravity = {g[0], g[1], 0.0};
  f.surface = s.choice("fluid.surface", "traction_free", {"traction_free", "rigid_lid"})
                      == "rigid_lid"
                  ? SurfaceCondition::rigid_lid
                  : SurfaceCondition::traction_free;
  // 3D has the regularised Newton method and ALG2; each refuses the
  // other's keys (they would be ignored).
  if (s.has("solver.method") and s.text("solver.method", std::nullopt) == "interior_point")
    s.fail("solver.method", "\"interior_point\" is not available in 3D yet; use \"newton\" "
                            "(regularised) or \"augmented_lagrangian\" (exact yield, ALG2)");
  f.method = s.choice("solver.method", "newton", {"newton", "augmented_lagrangian"}) == "newton"
                 ? FlowMethod::regularized_newton
                 : FlowMethod::augmented_lagrangian;
  if (f.method == FlowMethod::augmented_lagrangian)
  {
    for (const char* key : {"regularization.law", "regularization.m",
                            "regularization.strain_rate_floor", "solver.newton_max_iterations",
                            "solver.newton_rtol", "solver.stage_rtol", "solver.continuation_start",
                            "solver.continuation_factor"})
      if (s.has(key))
        s.fail(key, "is a parameter of the regularised Newton method, but solver.method = "
                    "\"augmented_lagrangian\" solves the exact yield stress (it would be "
                    "ignored): remove it, or set solver.method = \"newton\"");
    f.augmented = read_augmented_lagrangian(s);
  }
  else
  {
    if (s.has("augmented_lagrangian"))
      s.fail("augmented_lagrangian", "holds parameters of solver.method = "
                                     "\"augmented_lagrangian\", but this scene solves with "
                                     "\"newton\" (they would be ignored): remove the table, or "
                                     "set solver.method = \"augmented_lagrangian\"");
    s.choice("regularization.law", "papanastasiou", {"papanastasiou"});
    f.regularization_parameter
        = s.number("regularization.m", 1e3, Range{0.0, 1e10, false, true, "s"});
    f.strain_rate_floor = s.number("regularization.strain_rate_floor", f.strain_rate_floor,
                                   Range::between(0, 1, "1/s"));
    f.max_iterations = int(
        s.integer("solver.newton_max_iterations", f.max_iterations, Range::between(1, 1000)));
    f.rtol = s.number("solver.newton_rtol", f.rtol, Range{0.0, 0.1, false, true, ""});
    f.stage_rtol = s.number("solver.stage_rtol", f.stage_rtol, Range{0.0, 0.5, false, true, ""});
    f.continuation_start
        = s.number("solver.continuation_start", f.continuation_start, Range::positive(""));
    f.continuation_factor = s.number("solver.continuation_factor", f.continuation_factor,
                                     Range{1.0, 1e6, false, true, ""});
  }
  f.warm_start = s.flag("solver.warm_start", f.warm_start);
  const std::string linear = s.choice("solver.linear", "auto", {"auto", "direct", "iterative"});
  r.linear_auto = linear == "auto";
  f.linear.method = linear_method(linear == "auto" ? "iterative" : linear);
  f.linear.relative_tolerance = s.number("solver.linear_rtol", f.linear.relative_tolerance,
                                         Range{0.0, 0.1, false, true, ""});
  f.linear.max_iterations = int(
      s.integer("solver.linear_max_iterations", f.linear.max_iterations, Range::between(1, 1e6)));
  f.linear.restart
      = int(s.integer("solver.linear_restart", f.linear.restart, Range::between(1, 10000)));
  f.linear.velocity_multigrid
      = s.choice("solver.velocity_multigrid", f.linear.velocity_multigrid, {"gamg", "hypre"});
}

void read_box_soil(Scene& s, BoxRunSpec& r)
{
  r.rheology = read_rheology_parameters(s);
  if (!s.flag("consolidation.enabled", true))
  {
    r.ignored_keys = s.ignore({"consolidation", "soil", "permeability", "stiffness",
                               "consolidation_mesh", "consolidation_time"});
    return;
  }
  if (read_consolidation_model(s) == "plane")
    s.fail("consolidation.model",
           "\"plane\" (the 2D pore pressure round the pipe) is not available in a 3D scene: a "
           "box uses the column re-consolidation p'(depth, t); remove the key or set \"column\"");
  refuse_plane_keys(s);
  r.consolidation = read_consolidation_parameters(s);
  if (std::abs(r.consolidation->layer_thickness - r.geometry.height) > 1e-9 * r.geometry.height)
    s.fail("soil.layer_thickness", "must equal domain.height = " + std::to_string(r.geometry.height)
                                       + " m (the box is the liquefied layer)");
  r.consolidation_start
      = s.number("consolidation.start_time", 0.0, Range::between(0.0, 1e12, "s"));
}

void read_box_motion(Scene& s, BoxRunSpec& r)
{
  if (s.choice("motion.frame", "fixed_mesh", {"fixed_mesh", "ale"}) == "ale")
    s.fail("motion.frame", "\"ale\" (a mesh that follows the pipe, regenerated by gmsh) is not "
                           "available in 3D yet; \"fixed_mesh\" (constant-depth dragging, the "
                           "reduced model that matches ALE within 0.1 % in 2D) is");
  const char* names[2] = {"x", "y"};
  for (const char* n : names)
    if (s.choice(std::string("motion.") + n, "prescribed", {"prescribed", "free"}) == "free")
      s.fail(std::string("motion.") + n,
             "\"free\" (the pipe moved by Eq. 9) is not available in 3D yet; prescribe the "
             "velocity (motion.time, motion.velocity_x, motion.velocity_y)");
  const std::vector<double> time
      = s.numbers("motion.time", std::vector<double>{0.0}, Range::at_least(0.0, "s"));
  for (int i = 0; i < 2; ++i)
  {
    const std::string key = std::string("motion.velocity_") + names[i];
    VelocityHistory h{time, s.numbers(key, std::vector<double>(time.size(), 0.0),
                                      Range::between(-10.0, 10.0, "m/s"))};
    if (h.velocity.size() != time.size())
      s.fail(key, "needs one velocity per entry of motion.time (" + std::to_string(time.size())
                      + ")");
    try
    {
      h.validate();
    }
    catch (const std::invalid_argument& e)
    {
      s.fail("motion.time", e.what());
    }
    r.velocity[i] = h;
  }
  if (r.geometry.half_width)
    for (double v : r.velocity[0].velocity)
      if (v != 0)
        s.fail("motion.velocity_x",
               "must be 0 with domain.symmetry = \"vertical\" or \"quarter\": the plane x = "
               "pipe_x is a symmetry plane of vertical motion only; use \"none\" or "
               "\"mid_length\"");
}
} // namespace

bool is_box_scene(const std::filesystem::path& file)
{
  try
  {
    const toml::table t = toml::parse_file(file.string());
    return t["domain"]["kind"].value_or(std::string()) == "box";
  }
  catch (const std::exception&)
  {
    return false;
  }
}

BoxRunSpec read_box_run(Scene& s, double max_cells)
{
  BoxRunSpec r;
  read_box_domain(s, r, max_cells);
  read_box_solver(s, r);
  read_box_soil(s, r);
  read_box_motion(s, r);
  r.end_time = s.number("time.end_time", std::nullopt, Range::positive("s"));
  r.time_step = s.number("time.step", std::min(0.5, r.end_time),
                         Range::between(1e-9, r.end_time, "s"));
  r.output_interval = s.number("output.interval", r.end_time / 10,
                               Range::between(r.time_step, 1e12, "s"));
  r.profile_slices = int(s.integer("output.profile_slices", 10, Range::between(1, 10000)));
  r.xdmf = s.flag("output.xdmf", true);
  try
  {
    r.flow.validate();
  }
  catch (const std::invalid_argument& e)
  {
    throw SceneError(s.file() + ": " + e.what());
  }
  return r;
}

} // namespace liquepipe::io
