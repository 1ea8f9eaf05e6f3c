#include "scene/PlaneConsolidationScene.h"

#include "scene/FlowScene.h"
#include "scene/RunScene.h"

#include <cmath>

namespace liquepipe::io
{

std::string read_consolidation_model(Scene& s)
{
  return s.choice("consolidation.model", "column", {"column", "plane"});
}

void refuse_plane_keys(const Scene& s)
{
  for (const char* key : {"drainage.base", "drainage.walls", "drainage.pipe", "trench.top_width",
                          "trench.bottom_width", "trench.depth"})
    if (s.has(key))
      s.fail(key, "is a key of the plane model; the column model (consolidation.model = "
                  "\"column\", the default) drains at the surface only: add "
                  "consolidation.model = \"plane\", or remove the key");
}

std::vector<int> read_drainage(Scene& s, std::vector<std::pair<std::string, std::string>>& kinds)
{
  using meshing::BoundaryTag;
  std::vector<int> drained = {BoundaryTag::free_surface};
  kinds.emplace_back("surface", "drained");
  const std::pair<const char*, int> keys[] = {
      {"base", BoundaryTag::bottom}, {"walls", BoundaryTag::side_wall}, {"pipe", BoundaryTag::pipe}};
  for (auto [key, tag] : keys)
  {
    const std::string kind
        = s.choice(std::string("drainage.") + key, "impervious", {"impervious", "drained"});
    kinds.emplace_back(key, kind);
    if (kind == "drained")
      drained.push_back(tag);
  }
  return drained;
}

PlaneConsolidationSpec read_plane_consolidation(Scene& s)
{
  PlaneConsolidationSpec p;
  p.soil = read_consolidation_parameters(s);
  using meshing::BoundaryTag;
  p.drained = {BoundaryTag::free_surface};
  p.drainage.emplace_back("surface", "drained");
  if (!s.has("domain"))
  {
    // A laterally uniform layer: the column's rows, a strip H/10 wide.
    p.strip = true;
    p.tank.height = p.soil.layer_thickness;
    p.tank.width = 0.1 * p.soil.layer_thickness;
    for (const char* key : {"base", "walls"})
    {
      const std::string kind
          = s.choice(std::string("drainage.") + key, "impervious", {"impervious", "drained"});
      // (The strip's walls stand for the layer's lateral extent, which has
      // none: one cell wide, both of its wall nodes would hold u_e = 0, so
      // every node, and u_e = 0, U = 100 % from t = 0; issue 36.)
      if (kind == "drained" and std::string(key) == "walls")
        s.fail("drainage.walls",
               "= \"drained\" in a laterally uniform layer (a plane scene without "
               "[domain]): such a layer extends without end sideways and its walls are "
               "symmetry lines that no water crosses; to drain through side walls give the "
               "tank as a [domain] (kind = \"tank\", width, height, ...), or remove the key");
      p.drainage.emplace_back(key, kind);
      if (kind == "drained")
        p.drained.push_back(std::string(key) == "base" ? BoundaryTag::bottom
                                                       : BoundaryTag::side_wall);
    }
    p.output = read_consolidation_output(s, p.soil);
    p.maps = s.flag("output.maps", false);
    if (s.has("rheology"))
      p.rheology = read_rheology_parameters(s);
    return p;
  }
  const DomainSpec d = read_domain(s);
  if (d.kind == "annulus")
    s.fail("domain.kind", "is \"annulus\"; plane consolidation needs a soil surface: \"tank\" "
                          "or \"half_tank\"");
  p.tank = d.tank;
  // u_e is P1: straight-sided triangles (a P2 geometry would ask XDMF for
  // P2 output fields).
  p.tank.order = 1;
  if (std::abs(p.tank.height - p.soil.layer_thickness) > 1e-9 * p.soil.layer_thickness)
    s.fail("domain.height", "= " + std::to_string(p.tank.height) + " m differs from "
           "soil.layer_thickness = " + std::to_string(p.soil.layer_thickness)
           + " m; the soil fills the tank (its surface, y = height, is drained): give both "
             "the same value");
  p.drainage.clear();
  p.drained = read_drainage(s, p.drainage);
  // Around a pipe the probes are the pipe's crown, invert and springline
  // (as in `run`, which refuses output.depths too): depths would be unused.
  if (s.has("output.depths"))
    s.fail("output.depths", "places the probes of a laterally uniform layer (a plane scene "
                            "without [domain]); around the pipe of [domain] the probes are its "
                            "crown, invert and springline (probes.csv) and u_e everywhere is in "
                            "maps.csv and fields.xdmf: remove output.depths");
  p.output = read_consolidation_output(s, p.soil, false);
  p.maps = s.flag("output.maps", true);
  if (s.has("rheology"))
    p.rheology = read_rheology_parameters(s);
  return p;
}

ConsolidateSpec read_consolidate(Scene& s)
{
  ConsolidateSpec c;
  c.name = read_scene_name(s);
  if (read_consolidation_model(s) == "plane")
    c.plane = read_plane_consolidation(s);
  else
  {
    refuse_plane_keys(s);
    c.column = read_consolidation_parameters(s);
    c.output = read_consolidation_output(s, c.column);
  }
  s.check_no_unknown_keys();
  return c;
}

} // namespace liquepipe::io
