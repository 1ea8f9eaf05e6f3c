// liquepipe — reading a plane (2D) re-consolidation scene: the soil's
// cross-section around a pipe held in place, with its drainage boundaries.
#pragma once

#include "consolidation/ConsolidationParameters.h"
#include "meshing/PipeMeshes.h"
#include "rheology/EnhancedBingham.h"
#include "scene/ConsolidationScene.h"
#include "scene/Scene.h"

#include <optional>
#include <string>
#include <vector>

namespace liquepipe::io
{

/// @brief `consolidation.model` of a scene: "column" (the paper's 1D model,
/// the default) or "plane".
std::string read_consolidation_model(Scene& scene);

/// @brief Refuse the plane model's [drainage] and [trench] keys in a scene
/// of the column model (which drains at the top only), naming the key and
/// the fix.
void refuse_plane_keys(const Scene& scene);

/// @brief [drainage] of a plane scene: base, walls, pipe "impervious" (the
/// default) or "drained"; the surface always drains. Returns the drained
/// meshing::BoundaryTag values and appends each boundary's kind to `kinds`.
std::vector<int> read_drainage(Scene& scene,
                               std::vector<std::pair<std::string, std::string>>& kinds);

/// What a plane re-consolidation scene asks for.
struct PlaneConsolidationSpec
{
  ConsolidationParameters soil;  ///< laws, time stepping, Newton ([soil] ... [consolidation_time])
  /// No [domain]: a laterally uniform layer, one column of quadrilaterals
  /// at the column model's rows (the plane model then is the column model).
  bool strip = false;
  meshing::TankGeometry tank;    ///< [domain] (straight-sided triangles: u_e is P1)
  std::vector<int> drained;      ///< meshing::BoundaryTag values with u_e = 0
  /// [drainage]: the kind of each boundary ("drained" or "impervious"),
  /// by the key's name (surface, base, walls, pipe)
  std::vector<std::pair<std::string, std::string>> drainage;
  ConsolidationOutput output;    ///< [time], [output] (depths: a uniform layer's probes)
  bool maps = true;              ///< output.maps: nodal u_e at every output time (maps.csv)
  /// [rheology] if given: the yield stress and viscosity of Eqs. 4-7 from
  /// the local p'(x, y) as outputs (fields.xdmf, maps.csv)
  std::optional<EnhancedBinghamParameters> rheology;
};

/// @brief Read a `consolidation.model = "plane"` scene: [domain] (kind
/// "tank" or "half_tank"; height = soil.layer_thickness, the drained
/// surface at y = height; no [domain]: a laterally uniform layer),
/// [drainage] (base, walls, pipe: "impervious" by default, or "drained";
/// the surface is always drained), the soil tables of the column model and
/// [time]/[output]. SceneError on bad input.
PlaneConsolidationSpec read_plane_consolidation(Scene& scene);

/// What a `consolidate` scene asks for: the column model or the plane one.
struct ConsolidateSpec
{
  std::string name;                           ///< scene.name
  std::optional<PlaneConsolidationSpec> plane; ///< consolidation.model = "plane"
  ConsolidationParameters column;             ///< the column model (no `plane`)
  ConsolidationOutput output;                 ///< the column model's [time], [output]
};

/// @brief Read and validate a whole `consolidate` scene as the command runs
/// it: [scene], consolidation.model, then the column or the plane model's
/// tables; keys no reader used are refused (check_no_unknown_keys). The one
/// reader of `consolidate` scenes (the command, and the cases of a study).
/// SceneError on bad input.
ConsolidateSpec read_consolidate(Scene& scene);

} // namespace liquepipe::io
