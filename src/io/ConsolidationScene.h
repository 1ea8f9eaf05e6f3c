// liquepipe — reading the re-consolidation part of a scene into parameter structs.
#pragma once

#include "../consolidation/Reconsolidation1D.h"
#include "Scene.h"

#include <vector>

namespace liquepipe::io
{

/// @brief What the `consolidate` command writes, and when.
struct ConsolidationOutput
{
  double end_time = 600;             ///< [s]
  std::vector<double> times;         ///< isochrone output times [s], sorted, t=0 first
  std::vector<double> depths;        ///< time-series depths [m]
  bool xdmf = true;                  ///< write fields.xdmf/.h5
  bool plots = true;                 ///< call scripts/plot_consolidation.py
};

/// @brief Read tables [soil], [permeability], [stiffness], [consolidation_mesh]
/// and [consolidation_time] into the solver's parameter struct, with defaults
/// and range checks (SceneError on bad input).
ConsolidationParameters read_consolidation_parameters(Scene& scene);

/// @brief Read [time] and [output] of a `consolidate` scene.
ConsolidationOutput read_consolidation_output(Scene& scene,
                                              const ConsolidationParameters& p);

} // namespace liquepipe::io
