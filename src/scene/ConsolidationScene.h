// liquepipe — reading the re-consolidation part of a scene into parameter structs.
#pragma once

#include "consolidation/Reconsolidation1D.h"
#include "scene/Scene.h"

#include <vector>

namespace liquepipe::io
{

/// @brief What the `consolidate` command writes, and when.
struct ConsolidationOutput
{
  double end_time = 600;             ///< [s]
  double interval = 20;              ///< isochrones every this many seconds [s]
  std::vector<double> extra_times;   ///< and at these [s], sorted
  /// @brief The first isochrone output time after `t` (the previous one),
  /// end_time last: multiples of interval, the extra times and end_time,
  /// merged where closer than 1e-6 end_time. Computed, not stored: the
  /// memory does not grow with end_time / interval.
  double next_time(double t) const;
  /// Maximum number of isochrone outputs (end_time / interval).
  static constexpr double max_outputs = 1e5;
  /// Maximum number of accepted steps of a run (it stops when the layer has
  /// re-consolidated; this bounds a layer that never does).
  static constexpr int max_steps = 1000000;
  std::vector<double> depths;        ///< time-series depths [m]
  bool xdmf = true;                  ///< write fields.xdmf/.h5
  bool plots = true;                 ///< run `python3 -m liquepipe_tools.plot consolidation`
};

/// @brief The soil of a zone at `prefix` (e.g. "trench."): its soil.*,
/// permeability.* and stiffness.* keys, each defaulting to the base soil's
/// value (the time stepping and mesh settings are the base's).
ConsolidationParameters read_zone_soil(Scene& scene, const std::string& prefix,
                                       const ConsolidationParameters& base);

/// @brief Read tables [soil], [permeability], [stiffness], [consolidation_mesh]
/// and [consolidation_time] into the solver's parameter struct, with defaults
/// and range checks (SceneError on bad input).
ConsolidationParameters read_consolidation_parameters(Scene& scene);

/// @brief Read [time] and [output] of a `consolidate` scene; output.depths
/// only if `depths` (a scene whose probes are elsewhere leaves it unread:
/// refused as unknown, and absent from the resolved scene).
ConsolidationOutput read_consolidation_output(Scene& scene,
                                              const ConsolidationParameters& p,
                                              bool depths = true);

} // namespace liquepipe::io
