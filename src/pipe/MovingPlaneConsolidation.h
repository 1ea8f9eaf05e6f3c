// liquepipe — the plane (2D) re-consolidation on the flow mesh of a coupled
// run: u_e(x, y, t) dissipates around the moving pipe (Eqs. 11-14 in 2D)
// and moves with the sand, and tau_y, eta follow the local p'(x, y, t)
// (Eqs. 4-7), removing the paper's limitation (i).
#pragma once

#include "consolidation/PlaneConsolidation.h"
#include "meshing/PipeMeshes.h"
#include "rheology/EnhancedBingham.h"

#include <array>
#include <memory>
#include <span>
#include <vector>

namespace liquepipe
{

/// @brief The plane re-consolidation of a run: its drained boundaries.
struct PlaneSoilParameters
{
  /// meshing::BoundaryTag values with u_e = 0 (the surface always)
  std::vector<int> drained_tags = {meshing::BoundaryTag::free_surface};
  /// Soil zones (their outlines mesh curves, e.g. TankGeometry::trench)
  /// with their own soil and r_u,0; outside them the run's soil.
  std::vector<SoilZone> zones;
  /// The rheology (Eqs. 4-7) of each zone, as `zones`.
  std::vector<EnhancedBinghamParameters> zone_rheology;
  /// The sand stays in the domain (walls and pipe hold it; the drained
  /// surface carries no strain out): the transport conserves its water. A
  /// velocity through the walls (a test's uniform translation) is not.
  bool closed = true;
};

/// u_e and p' at the pipe: crown, invert, springlines (SI).
struct PipeProbes
{
  /// crown, invert, springline at -x, springline at +x [Pa]
  std::array<double, 4> excess_pore_pressure = {0, 0, 0, 0};
  std::array<double, 4> effective_stress = {0, 0, 0, 0};
};

/// @brief PlaneConsolidation on the (moving, regenerated) flow mesh: P1
/// u_e at the flow mesh's vertices, on its partition.
///
/// Transport with the sand (the issue's "carry them with the mesh nodes and
/// add the advection by v - v_mesh"): the state lives on the mesh nodes and
/// moves with them; what the sand moved relative to the nodes over a step,
/// delta = v dt - (x_now - x_then), is taken semi-Lagrangian: each node
/// takes the state found at x - delta, interpolated in P1 by PointEvaluator
/// (so across ranks too), with BFECC's error compensation (second order;
/// first order where a limiter finds an over- or undershoot). Then the
/// diffusion step runs on the nodes where they are. v is the last accepted
/// flow's velocity (explicit in the transport, as the data flow of a step
/// is consolidation -> rheology -> flow). The state carried is
/// PlaneConsolidation::material_state() (the volumetric strain and the
/// initial effective stress; u_e follows the total stress). Its numerical
/// diffusion is measured by CTest plane.transport (a Gaussian carried 5 D;
/// the numbers in demos/plane_consolidation/README.md), far below plain
/// linear interpolation's.
/// Where the mesh follows the sand (delta = 0) nothing is interpolated:
/// exact.
///
/// Water is conserved: the semi-Lagrangian update and the transfer onto a
/// regenerated mesh neither create nor destroy strain (the water the sand
/// has given off). A regenerated mesh takes the state by interpolation at
/// its nodes, corrected so that each node holds the water the old state had
/// around it (conserve_locally in the .cpp: an interpolation of a drained
/// boundary's thin consolidated layer would otherwise move water towards it
/// or make some, at every regeneration); what remains of the total, after
/// either update, is scaled out (max_water_correction()). The water balance
/// (volume change against water expelled) then holds to the Newton
/// tolerance however often the mesh is regenerated (issue 36).
///
/// Steps are tentative until committed (a coupled step that is retried
/// starts again from the committed state).
class MovingPlaneConsolidation
{
public:
  /// @param[in] domain the flow mesh (curved triangles) and its boundary tags
  /// @param[in] parameters the soil, its time stepping and Newton settings
  /// @param[in] surface_elevation y of the drained surface [m]
  /// @param[in] start_time consolidation time at the start [s] (the state
  /// is advanced to it on the fixed initial mesh)
  MovingPlaneConsolidation(const meshing::Domain& domain,
                           const ConsolidationParameters& parameters,
                           double surface_elevation, const PlaneSoilParameters& plane,
                           double start_time);
  ~MovingPlaneConsolidation();

  /// @brief Carry the committed state onto a regenerated mesh of the same
  /// domain and commit it there. Collective.
  void move_to_mesh(const meshing::Domain& domain);

  /// @brief The tentative state at consolidation time `t` >= time(): from
  /// the committed state, the sand moved past the nodes (velocity
  /// `sand_velocity`, a P2 vector field on the current mesh, or none: at
  /// rest) over t - time(), then diffusion to t. Collective.
  /// @throws ConsolidationError if the diffusion steps fail
  void advance_to(double t, const dolfinx::fem::Function<double>* sand_velocity);
  /// Accept the tentative state.
  void commit();
  /// Committed consolidation time [s].
  double time() const { return _committed_time; }

  /// p' = max(sigma'_v, 0) at every P1 dof (owned and ghosts) [Pa].
  std::vector<double> effective_stress() const { return _solver->effective_stress(); }
  /// @brief u_e and p' at the pipe boundary node closest to its crown,
  /// invert and springlines. Collective.
  PipeProbes probes(std::array<double, 2> centre, double radius) const;
  /// The solver on the current mesh.
  PlaneConsolidation& solver() { return *_solver; }
  const PlaneConsolidation& solver() const { return *_solver; }

  /// Store / restore the committed state (this rank's part; the mesh must be
  /// the one it was stored on, at the same position).
  void save_state(io::StateArchive& archive, const std::string& prefix) const;
  void load_state(const io::StateArchive& archive, const std::string& prefix);

  /// Wall time by activity [s].
  struct Timings
  {
    double diffusion = 0; ///< the consolidation's Newton steps
    double transport = 0; ///< the semi-Lagrangian update
    double transfer = 0;  ///< onto regenerated meshes
  };
  const Timings& timings() const { return _timings; }
  /// Accepted diffusion steps so far (committed or not).
  int steps() const { return _steps; }
  /// Largest slip of the sand past the nodes in one transport [m].
  double max_slip() const { return _max_slip; }
  /// @brief Largest relative correction of the strains that kept a
  /// transport or a transfer from creating or destroying water (|factor -
  /// 1| of PlaneConsolidation::set_material_state) [-].
  double max_water_correction() const { return _max_correction; }
  /// The water those corrections scaled in or out, summed [m^2/m] (against
  /// the water expelled: how much of it they moved).
  double water_corrected() const { return _water_corrected; }

private:
  /// Set the solver's state to the committed one evaluated at `points`
  /// (owned dofs, (n, 3)) of `target` (the same or a new solver).
  void carry(PlaneConsolidation& target, std::span<const double> points);
  /// The committed state moved with the sand: each owned node takes it from
  /// its departure point ((n, 3)), second order (BFECC).
  void transport(const std::vector<double>& departure);
  void record_correction(double factor, const char* what);

  ConsolidationParameters _parameters;
  PlaneSoilParameters _plane;
  SoilLayout _layout;
  double _surface_elevation;
  std::unique_ptr<PlaneConsolidation> _solver;
  std::vector<double> _x_committed; ///< dof coordinates of the committed state (all dofs)
  double _committed_time = 0;
  bool _tentative = false;
  Timings _timings;
  double _max_slip = 0;
  double _committed_volume_change = 0; ///< of the committed state, on its nodes [m^2/m]
  double _max_correction = 0, _water_corrected = 0;
  int _steps = 0, _committed_steps = 0;
};

} // namespace liquepipe
