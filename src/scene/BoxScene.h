// liquepipe — scene files of the 3D pipe in a box (domain.kind = "box",
// issue 38): a rigid pipe of finite length (or spanning the box) dragged at
// constant depth through re-consolidating liquefied sand.
#pragma once

#include "consolidation/ConsolidationParameters.h"
#include "flow/BinghamStokes3D.h"
#include "meshing/PipeBox.h"
#include "pipe/PipeMotion.h"
#include "rheology/EnhancedBingham.h"
#include "scene/Scene.h"

#include <filesystem>
#include <optional>

namespace liquepipe::io
{

/// Everything a 3D run reads from its scene, validated.
struct BoxRunSpec
{
  meshing::BoxGeometry geometry;
  Flow3DParameters flow;
  /// solver.linear = "auto": direct below auto_direct_cells cells
  /// (auto_direct_cells_alg2 for ALG2), iterative above (resolved once the
  /// mesh is built).
  bool linear_auto = true;
  EnhancedBinghamParameters rheology;
  /// consolidation.enabled: p'(depth, t) of the column (Eqs. 10-14)
  std::optional<ConsolidationParameters> consolidation;
  double consolidation_start = 0; ///< consolidation time at run time 0 [s]
  /// consolidation.enabled = false: the re-consolidation's keys the scene
  /// gives, accepted and unused (one warning names them)
  std::vector<std::string> ignored_keys;
  std::array<VelocityHistory, 2> velocity; ///< U_x(t), U_y(t) of the pipe [m/s]
  double end_time = 1;                     ///< [s]
  double time_step = 0.5;                  ///< [s], fixed
  double output_interval = 1;              ///< fields.xdmf and force_profile.csv [s]
  int profile_slices = 10;                 ///< force_profile.csv slices of the modelled pipe
  bool xdmf = true;
};

/// The mesh size below which solver.linear = "auto" picks the direct solver
/// (measured on the finite pipe at Bi = 10: MUMPS and FGMRES+GAMG within 15 %
/// at 28-48 k unknowns, about 7 k cells; README, demos/three_d).
constexpr double auto_direct_cells = 5000;
/// The same for ALG2, whose Stokes operator is factorised once per solve
/// and back-substituted at every iteration: direct is far ahead there
/// (towhata_3d, 25.6 k cells, 118 k unknowns: README, demos/three_d) and is
/// kept up to about 280 k unknowns, where MUMPS's factors reach some 6 GB.
constexpr double auto_direct_cells_alg2 = 60000;

/// @brief True if the scene file's [domain] has kind = "box" (the file is
/// parsed only for that; errors are left to the full reading).
bool is_box_scene(const std::filesystem::path& file);

/// @brief Read [domain] (box), [fluid], [regularization], [solver],
/// [rheology], [consolidation] with the re-consolidation tables, [motion],
/// [time] and [output]; SceneError (file, key, value, fix) on bad input,
/// including what 3D does not do (yet): the plane re-consolidation, ALE, a
/// free pipe.
/// @param[in] max_cells mesh size bound (--force lifts it)
BoxRunSpec read_box_run(Scene& scene, double max_cells);

} // namespace liquepipe::io
