// liquepipe — reading a coupled pipe-soil scene (`liquepipe run`).
#pragma once

#include "pipe/PipeSoilInteraction.h"
#include "scene/Scene.h"

#include <string>
#include <vector>

namespace liquepipe::io
{

/// What `run` writes.
struct RunOutput
{
  bool xdmf = true;          ///< fields.xdmf on the moving mesh
  double interval = 0.5;     ///< XDMF output every this many seconds [s]
  bool plots = true;         ///< run `python3 -m liquepipe_tools.plot flotation` (or dragging)
  double progress_interval = 2.0; ///< wall seconds between progress lines
  /// A checkpoint (checkpoint.toml, checkpoint.rank<k>.bin) at every output
  /// time and on SIGINT/SIGTERM, for `liquepipe run --restart DIR`.
  bool checkpoints = true;
  /// maps.csv (plane re-consolidation only): nodal u_e, p', tau_y, eta at
  /// every output time
  bool maps = false;
};

/// Everything a coupled run is built from (PipeSoilParameters: soil.model
/// from consolidation.enabled and consolidation.model), and what it writes.
struct RunSpec : PipeSoilParameters
{
  RunOutput output;
  /// consolidation.enabled = false: the re-consolidation's keys the scene
  /// gives, accepted and unused (Scene::ignore; one warning names them)
  std::vector<std::string> ignored_keys;
};

/// @brief The one warning about RunSpec::ignored_keys of the scene `file`
/// ("" if none).
std::string ignored_keys_warning(const std::string& file, const RunSpec& spec);

/// @brief Read [rheology] (Eqs. 4-7; defaults Table 3, pipe flotation), or
/// a zone's at `prefix` ("trench.") with `defaults` the base soil's.
EnhancedBinghamParameters read_rheology_parameters(Scene& scene, const std::string& prefix = "",
                                                   EnhancedBinghamParameters defaults = {});

/// @brief Read [domain] (tank or half_tank), [fluid], [regularization],
/// [solver], [rheology], [pipe], [initial], [consolidation] with the
/// re-consolidation tables ([soil], [permeability], [stiffness],
/// [consolidation_mesh], [consolidation_time]), [time], [coupling],
/// [mesh_motion] and [output]; SceneError on bad input.
RunSpec read_run(Scene& scene);

} // namespace liquepipe::io
