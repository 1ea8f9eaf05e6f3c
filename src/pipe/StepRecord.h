// liquepipe — what a coupled run reports per step and in total: the step
// record (pipe.csv's row) and the wall time by activity.
#pragma once

#include "ale/MeshPolicy.h"

#include <array>
#include <limits>

namespace liquepipe
{

/// What happened in one accepted time step (SI).
struct StepRecord
{
  int step = 0;
  double t = 0, dt = 0;
  std::array<double, 2> w = {0, 0}, v = {0, 0};
  std::array<double, 2> F_fluid = {0, 0}, F_struct = {0, 0};
  double p_eff_pipe = 0, tau_y_pipe = 0, eta_pipe = 0; ///< at the pipe centre depth
  int newton_iterations = 0;   ///< flow Newton iterations, accepted attempt
  int total_newton_iterations = 0; ///< including rejected attempts
  int coupling_iterations = 0; ///< staggered iterations (1 for implicit)
  int rejected = 0;            ///< rejected attempts before this step
  bool remeshed = false;
  RemeshReason remesh_reason = RemeshReason::none;
  /// |F_new - F_old| / |F_old - buoyancy| at a regeneration, both at the
  /// last accepted time and position (NaN if not remeshed or not measured).
  double remesh_jump = std::numeric_limits<double>::quiet_NaN();
  double mesh_quality = 1;     ///< MeshQuality::worst() of the accepted mesh
  double error_estimate = 0;   ///< [m]
  bool arrested = false;       ///< |v| of the free components < arrest_speed
  double wall_time = 0;        ///< [s] for this step
  /// Hydrodynamic resistance along the direction of motion,
  /// -(F_fluid - buoyancy) . e [N/m] (e: PipeSoilInteraction::drag_direction).
  double F_drag = 0;
  double u_e_pipe_top = 0;     ///< excess pore pressure at the pipe crown [Pa] (paper Fig. 10)
  double u_e_pipe_invert = 0;  ///< ... at the pipe invert [Pa]
  /// ... at the springlines at -x and +x [Pa]
  std::array<double, 2> u_e_pipe_springline = {0, 0};
  int mesh = 1;                ///< index of the mesh generation used
  double travel = 0;           ///< distance from where the mesh was generated [m]
};

/// Wall time of a run by activity [s].
struct LoopTimings
{
  double remesh = 0;    ///< gmsh, spaces, forms, mesh-motion set-up
  double transfer = 0;  ///< flow state onto a regenerated mesh
  double jump = 0;      ///< re-solves measuring the remesh jump
  double flow = 0;      ///< coupled flow solves (Newton)
  double consolidation = 0; ///< the re-consolidation solver (plane: its diffusion steps)
  double transport = 0; ///< plane: the state carried with the sand and onto new meshes
  double rheology = 0;  ///< tau_y, eta from p' at every mesh node
  double motion = 0;    ///< ALE moves and quality checks
};

} // namespace liquepipe
