#include "scene/FlowScene.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace liquepipe::io
{

std::string scene_keys(std::string m)
{
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{"AnnulusGeometry.inner_segments",
                                            "domain.pipe_segments"}})
    for (std::size_t at; (at = m.find(from)) != std::string::npos;)
      m.replace(at, from.size(), to);
  for (const std::string from : {"TankGeometry.", "AnnulusGeometry."})
    for (std::size_t at; (at = m.find(from)) != std::string::npos;)
      m.replace(at, from.size(), "domain.");
  return m;
}

DomainSpec read_domain(Scene& s)
{
  DomainSpec d;
  d.kind = s.choice("domain.kind", std::nullopt, {"tank", "half_tank", "annulus"});
  const Range pos = Range::positive("m");
  if (d.kind == "annulus")
  {
    auto& a = d.annulus;
    a.inner_radius = 0.5 * s.number("domain.pipe_diameter", std::nullopt, pos);
    a.outer_radius = s.number("domain.outer_radius", std::nullopt, pos);
    a.inner_segments = int(s.integer("domain.pipe_segments", a.inner_segments,
                                     Range::between(8, 4000, "(pi D/4000 on the pipe: finer than any study here needs)")));
    a.outer_size = s.number("domain.outer_size", std::nullopt, pos);
    a.order = 2;
    try
    {
      meshing::validate(a);
    }
    catch (const std::invalid_argument& e)
    {
      throw SceneError(s.file() + ": [domain]: " + scene_keys(e.what()));
    }
  }
  else
  {
    auto& t = d.tank;
    t.width = s.number("domain.width", std::nullopt, pos);
    t.height = s.number("domain.height", std::nullopt, pos);
    t.pipe_diameter = s.number("domain.pipe_diameter", std::nullopt, pos);
    t.pipe_x = s.number("domain.pipe_x", t.width / 2, Range{});
    t.pipe_y = s.number("domain.pipe_y", std::nullopt, Range{});
    t.half = d.kind == "half_tank";
    // (the half tank is the part x >= pipe_x of a tank of this width,
    // symmetric about the pipe: another pipe_x would mesh a different tank)
    if (t.half and std::abs(t.pipe_x - t.width / 2) > 1e-12 * t.width)
      s.fail("domain.pipe_x", "must be domain.width/2 = " + std::to_string(t.width / 2)
                                  + " m on a half_tank (the symmetry line of the full tank), "
                                    "or left out");
    t.pipe_segments = int(s.integer("domain.pipe_segments", t.pipe_segments,
                                    Range::between(8, 4000, "(pi D/4000 on the pipe: finer than any study here needs)")));
    t.far_size = s.number("domain.far_size", std::nullopt, pos);
    t.grading_distance = s.number("domain.grading_distance", 0.0,
                                  Range::at_least(0.0, "m (0: 2 D)"));
    t.order = 2;
    try
    {
      meshing::validate(t);
    }
    catch (const std::invalid_argument& e)
    {
      throw SceneError(s.file() + ": [domain]: " + scene_keys(e.what()));
    }
  }
  return d;
}

namespace
{
/// [regularization] and the regularised Newton's [solver] keys (read for
/// every method: the exact methods' drivers solve regularised too).
RegularizedNewtonParameters read_regularized_newton(Scene& s)
{
  RegularizedNewtonParameters p;
  const std::string law = s.choice("regularization.law", "papanastasiou",
                                   {"papanastasiou", "simple", "sqrt"});
  if (law == "papanastasiou")
  {
    p.regularization = Regularization::papanastasiou;
    p.regularization_parameter
        = s.number("regularization.m", 1e3, Range{0.0, 1e10, false, true, "s"});
  }
  else
  {
    p.regularization = law == "simple" ? Regularization::simple
                                       : Regularization::sqrt;
    p.regularization_parameter
        = s.number("regularization.epsilon", 1e-3, Range::positive("1/s"));
  }
  p.strain_rate_floor = s.number("regularization.strain_rate_floor",
                                 p.strain_rate_floor, Range::positive("1/s"));
  p.formulation = s.choice("solver.formulation", "primal", {"primal", "mixed"})
                          == "mixed"
                      ? Formulation::mixed
                      : Formulation::primal;
  const std::string lin = s.choice("solver.linearization", "newton",
                                   {"newton", "primal_dual", "auto"});
  p.linearization = lin == "primal_dual" ? Linearization::primal_dual
                    : lin == "auto"      ? Linearization::automatic
                                         : Linearization::newton;
  if (lin != "newton" and p.formulation == Formulation::mixed)
    s.fail("solver.linearization", "\"" + lin + "\" needs solver.formulation = \"primal\"");
  p.primal_dual_switch = s.number("solver.primal_dual_switch", p.primal_dual_switch,
                                  Range{0.0, 1.0, true, true, ""});
  p.chord_switch = s.number("solver.chord_switch", p.chord_switch,
                            Range{0.0, 1.0, true, false, "(0: every iteration refactorises)"});
  p.chord_contraction = s.number("solver.chord_contraction", p.chord_contraction,
                                 Range{0.0, 1.0, false, false, ""});
  p.max_iterations = int(s.integer("solver.newton_max_iterations", p.max_iterations,
                                   Range::between(1, 1000)));
  p.patience = int(s.integer("solver.newton_patience", p.patience, Range::between(1, 1000)));
  p.rtol = s.number("solver.newton_rtol", p.rtol, Range{0.0, 0.1, false, true, ""});
  p.stage_rtol = s.number("solver.stage_rtol", p.stage_rtol,
                          Range{0.0, 0.5, false, true, ""});
  p.line_search = s.flag("solver.line_search", p.line_search);
  p.continuation = s.flag("solver.continuation", p.continuation);
  p.direct_first = s.flag("solver.direct_first", p.direct_first);
  p.continuation_start = s.number("solver.continuation_start",
                                  p.continuation_start, Range::positive());
  p.continuation_factor = s.number("solver.continuation_factor",
                                   p.continuation_factor,
                                   Range{1.0, 1e6, false, true, ""});
  p.continuation_max_factor = s.number(
      "solver.continuation_max_factor", p.continuation_max_factor,
      Range::at_least(p.continuation_factor, "(>= continuation_factor)"));
  p.continuation_max_stages = int(s.integer(
      "solver.continuation_max_stages", p.continuation_max_stages, Range::between(1, 1000)));
  p.reuse_factorization = s.flag("solver.reuse_factorization", p.reuse_factorization);
  return p;
}

/// The [interior_point] keys, refused for another method (it would ignore
/// them).
constexpr std::array interior_point_keys
    = {"interior_point.max_iterations",       "interior_point.tolerance",
       "interior_point.step_to_boundary",     "interior_point.warm_start_gap",
       "interior_point.centrality_correctors", "interior_point.warm_start",
       "interior_point.reference_shear_rate", "interior_point.rigid_tolerance"};

/// [interior_point] (read for its method only: the resolved scene of
/// another method has no [interior_point] to refuse when it is run again).
InteriorPointParameters read_interior_point(Scene& s)
{
  InteriorPointParameters ip;
  ip.max_iterations = int(s.integer("interior_point.max_iterations", ip.max_iterations,
                                    Range::between(1, 100000)));
  ip.tolerance = s.number("interior_point.tolerance", ip.tolerance,
                          Range::between(1e-14, 0.1));
  ip.step_to_boundary = s.number("interior_point.step_to_boundary", ip.step_to_boundary,
                                 Range::between(0.5, 0.9999));
  ip.warm_start_gap = s.number("interior_point.warm_start_gap", ip.warm_start_gap,
                               Range{0.0, 0.5, true, true, ""});
  ip.centrality_correctors = int(s.integer("interior_point.centrality_correctors",
                                           ip.centrality_correctors, Range::between(0, 10)));
  const std::string warm
      = s.choice("interior_point.warm_start", "auto", {"auto", "on", "off"});
  ip.warm_start = warm == "on"    ? InteriorPointParameters::WarmStart::on
                  : warm == "off" ? InteriorPointParameters::WarmStart::off
                                  : InteriorPointParameters::WarmStart::automatic;
  ip.reference_shear_rate = s.number("interior_point.reference_shear_rate",
                                     ip.reference_shear_rate, Range::between(1e-9, 1e6, "1/s"));
  ip.rigid_tolerance = s.number("interior_point.rigid_tolerance", ip.rigid_tolerance,
                                Range::between(1e-12, 0.5));
  return ip;
}

/// solver.method, from the method table.
FlowMethod read_method(Scene& s)
{
  std::vector<std::string> keys;
  for (const FlowMethodTraits& m : flow_methods())
    keys.emplace_back(m.key);
  const std::string key = s.choice("solver.method", keys.front(), keys);
  // (choice() admits the table's keys only)
  return std::ranges::find(flow_methods(), key, &FlowMethodTraits::key)->method;
}
} // namespace

/// [augmented_lagrangian] (read for every method, as before the interior
/// point had keys of its own: resolved scenes of any method list them).
AugmentedLagrangianParameters read_augmented_lagrangian(Scene& s)
{
  AugmentedLagrangianParameters a;
  a.augmentation = s.number("augmented_lagrangian.augmentation", a.augmentation,
                            Range{0.0, 1e15, true, true, "Pa s"});
  a.augmentation_factor = s.number("augmented_lagrangian.augmentation_factor",
                                   a.augmentation_factor, Range::between(1e-4, 1e4));
  a.reference_shear_rate = s.number("augmented_lagrangian.reference_shear_rate",
                                    a.reference_shear_rate, Range::between(1e-9, 1e6, "1/s"));
  a.max_iterations = int(s.integer("augmented_lagrangian.max_iterations",
                                   a.max_iterations, Range::between(1, 1000000)));
  a.tolerance = s.number("augmented_lagrangian.tolerance", a.tolerance,
                         Range::between(1e-12, 0.5));
  a.force_tolerance = s.number("augmented_lagrangian.force_tolerance",
                               a.force_tolerance, Range::between(1e-14, 0.5));
  a.window = int(s.integer("augmented_lagrangian.window", a.window,
                           Range::between(1, 10000)));
  a.accelerate = s.flag("augmented_lagrangian.accelerate", a.accelerate);
  return a;
}

FlowParameters read_flow_parameters(Scene& s)
{
  FlowParameters p;
  p.density = s.number("fluid.density", p.density,
                       Range::between(0.0, 1e5, "kg/m^3 (soils: ~2000)"));
  auto g = s.numbers("fluid.gravity", std::vector<double>{0.0, -9.81},
                     Range{-100, 100, true, true, "m/s^2"});
  if (g.size() != 2)
    s.fail("fluid.gravity", "must have 2 components [g_x, g_y]");
  p.gravity = {g[0], g[1]};
  p.surface = s.choice("fluid.surface", "traction_free", {"traction_free", "rigid_lid"})
                      == "rigid_lid"
                  ? SurfaceCondition::rigid_lid
                  : SurfaceCondition::traction_free;
  p.newton = read_regularized_newton(s);
  p.method = read_method(s);
  if (p.method == FlowMethod::interior_point)
    p.interior_point = read_interior_point(s);
  else
    for (const char* key : interior_point_keys)
      if (s.has(key))
        s.fail(key, "is a parameter of solver.method = \"interior_point\", but this scene "
                    "solves with solver.method = \""
                        + std::string(flow_method_traits(p.method).key)
                        + "\" (it would be ignored): set solver.method = \"interior_point\", "
                          "or remove [interior_point]");
  p.augmented = read_augmented_lagrangian(s);
  // PETSc's own LU does not pivot: the zero pressure block of these
  // saddle-point systems stops it at the first factorisation (and it runs
  // on one rank only).
  if (s.has("solver.lu_package") and s.text("solver.lu_package", std::nullopt) == "petsc")
    s.fail("solver.lu_package",
           "PETSc's own LU does not pivot and fails on the flow's saddle-point systems (zero "
           "pivot in the pressure block), and runs on one MPI rank only; allowed: \"mumps\" "
           "(the default), \"superlu_dist\" (serial and MPI), \"umfpack\", \"klu\" (one MPI "
           "rank)");
  p.lu_package = s.choice("solver.lu_package", p.lu_package,
                          {"mumps", "superlu_dist", "umfpack", "klu"});
  return p;
}

void check_lu_package(const std::string& file, const FlowParameters& p, int ranks)
{
  if (ranks > 1 and (p.lu_package == "umfpack" or p.lu_package == "klu"))
    throw SceneError(file + ": key 'solver.lu_package' = \"" + p.lu_package + "\": "
                     + "SuiteSparse's " + p.lu_package + " factorises on one MPI rank only, and "
                     + "this flow is on " + std::to_string(ranks) + " ranks; use \"mumps\" (the "
                     + "default) or \"superlu_dist\" under mpirun, or run it on one rank "
                     + "(a study's or pipeline's --group-size 1)");
}

FluidSpec read_fluid(Scene& s)
{
  FluidSpec f;
  f.viscosity = s.number("fluid.viscosity", std::nullopt,
                         Range{0.0, 1e12, false, true, "Pa s"});
  f.yield_stress = s.number("fluid.yield_stress", 0.0, Range::between(0.0, 1e9, "Pa"));
  return f;
}

meshing::Domain build_domain(MPI_Comm comm, const DomainSpec& spec)
{
  return spec.kind == "annulus" ? meshing::build_annulus(comm, spec.annulus)
                                : meshing::build_tank(comm, spec.tank);
}

MeshSequenceParameters read_mesh_sequence(Scene& s, const DomainSpec& domain)
{
  MeshSequenceParameters q;
  q.coarse_levels = int(s.integer("adaptivity.coarse_levels", 0, Range::between(0, 6)));
  q.adapt_cycles = int(s.integer("adaptivity.cycles", 0, Range::between(0, 12)));
  q.target_unknowns = s.integer("adaptivity.target_unknowns", 0,
                                Range::between(0, 1000000));
  q.repeat_final = int(s.integer("adaptivity.repeat_final", 0, Range::between(0, 12)));
  q.intermediate_rtol = s.number("adaptivity.intermediate_rtol", q.intermediate_rtol,
                                 Range{0.0, 0.1, false, true, ""});
  q.sizes.exponent = s.number("adaptivity.exponent", q.sizes.exponent,
                              Range::between(0.5, 8));
  q.sizes.max_refinement = s.number("adaptivity.max_refinement", q.sizes.max_refinement,
                                    Range::between(1, 16));
  q.sizes.max_coarsening = s.number("adaptivity.max_coarsening", q.sizes.max_coarsening,
                                    Range::between(1, 16));
  q.sizes.gradation = s.number("adaptivity.gradation", q.sizes.gradation,
                               Range::between(0, 100));
  q.sizes.steps_per_octave = int(s.integer("adaptivity.size_steps_per_octave",
                                           q.sizes.steps_per_octave, Range::between(0, 64)));
  q.count_tolerance = s.number("adaptivity.count_tolerance", q.count_tolerance,
                               Range::between(0.01, 1));
  if (q.coarse_levels > 0 and q.adapt_cycles > 0)
    s.fail("adaptivity.coarse_levels",
           "cannot be combined with adaptivity.cycles (an adaptive sequence "
           "already starts on the scene's coarse mesh): set one of them to 0");
  if (q.adapt_cycles > 0 and domain.kind != "tank")
    s.fail("adaptivity.cycles", "adaptive meshes need domain.kind = \"tank\" (got \""
                                    + domain.kind + "\"); use coarse_levels instead");
  if (q.repeat_final >= std::max(q.adapt_cycles, 1))
    s.fail("adaptivity.repeat_final", "must be smaller than adaptivity.cycles = "
                                          + std::to_string(q.adapt_cycles));
  if (q.adapt_cycles == 0 and q.target_unknowns > 0)
    s.fail("adaptivity.target_unknowns", "needs adaptivity.cycles >= 1");
  if (domain.kind == "tank")
  {
    // Element sizes stay between a 1/100000 pipe edge and the far size.
    q.sizes.min_size = std::numbers::pi * domain.tank.pipe_diameter / 100000;
    q.sizes.max_size = domain.tank.far_size;
  }
  return q;
}

meshing::Domain build_domain(MPI_Comm comm, const DomainSpec& spec,
                             double size_factor, const SizeMap* map)
{
  DomainSpec d = spec;
  auto edges = [&](int n)
  { return std::max(8, 4 * int(std::lround(n / size_factor / 4))); };
  if (d.kind == "annulus")
  {
    d.annulus.inner_segments = edges(d.annulus.inner_segments);
    d.annulus.outer_size *= size_factor;
  }
  else
  {
    d.tank.pipe_segments = edges(d.tank.pipe_segments);
    d.tank.far_size *= size_factor;
    if (map)
    {
      d.tank.size_map = map->triangles;
      d.tank.pipe_boundary_size = map->pipe_size;
    }
  }
  return build_domain(comm, d);
}

} // namespace liquepipe::io
