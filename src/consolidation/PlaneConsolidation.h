// liquepipe — 2D (plane strain) re-consolidation of the soil's cross-section
// around a pipe: the paper's Eqs. (11)-(14) in two dimensions, removing its
// limitation (i) (a 1D pore-pressure model).
#pragma once

#include "consolidation/ConsolidationSolver.h"
#include "consolidation/SoilZones.h"

#include <functional>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <memory>
#include <vector>

namespace liquepipe
{

/// @brief Excess pore pressure u_e(x, y, t) on a 2D soil domain (y up, the
/// drained surface at y = surface_elevation), with the column model's laws:
/// Rendulic-type uncoupled consolidation, geostatic total stresses,
///     d/dt ln(1 + e) = div((k(e, sigma'_v)/gamma_w) grad u_e),
/// ln(1 + e) from Eq. (12) at fixed depth d = y_s - y, sigma'_v = gamma' d -
/// u_e, k of Eq. (13) and E_oed of Eq. (14) (forms/plane_consolidation.py).
/// For a laterally uniform layer this is the column model (Eqs. 11-12).
///
/// Boundaries: facets whose tag is in `drained_tags` have u_e = 0; every
/// other boundary is impervious (zero flux, the natural condition). The
/// mesh (straight triangles or quadrilaterals, or the flow meshes' curved
/// 6-node triangles; u_e is P1) may be distributed: the solver runs on the
/// mesh's communicator. On a moving mesh the forms see the current node
/// positions; what the sand carries when it moves relative to the nodes is
/// material_state() (MovingPlaneConsolidation does the carrying).
///
/// The mean effective stress is the current vertical effective stress,
/// p' = max(sigma'_v, 0), sigma'_v = gamma' d - u_e: for a fully liquefied
/// start (r_u,0 = 1) this is the paper's p' = -Delta u_e (Eq. 10), and a
/// soil that never liquefied (r_u,0 = 0) keeps its full effective stress.
/// Where flow around an obstacle raises u_e above its start (below an
/// impervious pipe) sigma'_v < 0: the soil stays
/// liquefied, p' = 0.
class PlaneConsolidation : public ConsolidationSolver
{
public:
  /// @param[in] mesh the 2D soil domain
  /// @param[in] facets facet tags of its boundary
  /// @param[in] parameters the soil, time stepping and Newton settings
  /// (`cells` and `mesh_grading` are the column model's and unused;
  /// `layer_thickness` scales the tolerances, gamma' H)
  /// @param[in] surface_elevation y of the drained surface [m]
  /// @param[in] drained_tags facet tags with u_e = 0
  /// @param[in] zones soil zones with their own laws and r_u,0 (the flow
  /// meshes' curved cells only; the outlines must be mesh curves). Without
  /// them the soil is `parameters` throughout.
  /// @pre at least one facet carries a drained tag
  PlaneConsolidation(std::shared_ptr<dolfinx::mesh::Mesh> mesh,
                     const dolfinx::mesh::MeshTags<std::int32_t>& facets,
                     const ConsolidationParameters& parameters, double surface_elevation,
                     std::vector<int> drained_tags, const SoilLayout* zones = nullptr);
  ~PlaneConsolidation();

  /// Largest u_e [Pa] (collective).
  double max_excess_pore_pressure() const override;
  /// Smallest u_e [Pa] (collective).
  double min_excess_pore_pressure() const;
  /// @brief True once the soil has fully re-consolidated: the column
  /// model's criterion (ConsolidationSolver), max u_e(t = 0) over the nodes.
  /// Collective.
  bool fully_reconsolidated() const override;

  /// @brief Net flux of pore water out of the domain through the facets
  /// tagged `tag` over the last step [m^2/s per metre], from the residual at
  /// the tag's nodes (the variationally consistent flux): the outflow on a
  /// drained boundary, zero to the Newton tolerance on an impervious one.
  /// Nodes shared with a drained boundary count for the drained one.
  double boundary_flux(int tag) const;
  /// Water expelled through the drained facets tagged `tag` since t = 0
  /// [m^2 per metre].
  double expelled_water(int tag) const;
  /// Water expelled through the drained facets tagged `tag` from the nodes
  /// of zone `zone` since t = 0 [m^2/m] (0 without zones).
  double expelled_water(int tag, int zone) const;
  /// Water expelled through all drained boundaries since t = 0 [m^2/m].
  double expelled_water() const;
  /// @brief The volume change of the soil since t = 0 [m^2/m], int ln((1 +
  /// e0)/(1 + e)) dA: equals expelled_water() to the Newton tolerance.
  /// Collective.
  double volume_change() const;
  /// Average degree of dissipation U = 1 - int u_e dA / int u_e(t = 0) dA [-].
  double degree_of_dissipation() const { return _degree; }

  /// @brief P1 fields for output, refreshed: u_e, sigma_v_eff, void_ratio,
  /// permeability, oedometer_stiffness, p_eff (SI). Collective.
  std::vector<std::shared_ptr<const dolfinx::fem::Function<double>>> output_fields();

  /// @brief What the sand carries, as P1 functions on the nodes, for the
  /// state computed with the nodes at `positions` (all dofs, (n, 3); the
  /// current ones if empty): the volumetric strain since t = 0, Psi(sigma'_v)
  /// - Psi(sigma'_v0) [-], at the last accepted step and at the step before
  /// it (on a zone outline the mean over the zones around the node).
  ///
  /// Saturated sand that moves to another depth takes the change of total
  /// (geostatic) stress undrained, with Skempton's B = 1: its strain (void
  /// ratio) and so its effective stress stay, its u_e = gamma' d - sigma'_v
  /// follows the total stress. (Carrying u_e itself would put the moved sand
  /// off its compression curve, sigma'_v changing by gamma' per metre with
  /// no volume change, and the storage term would turn that into a spurious
  /// flow of water.)
  ///
  /// Why strain and not sigma'_v: the strain is the water the sand has
  /// given off (expelled_water() is its integral), so a transfer that
  /// carries it can conserve water. And on a drained boundary u_e = 0 from
  /// t = 0 on, so there sigma'_v = sigma'_v0 = gamma' d with no strain:
  /// carrying sigma'_v would spread that consolidated boundary into the
  /// nodes of a new mesh next to it at every regeneration (sand consolidated
  /// with no water expelled, a result that moved with the number of
  /// regenerations: demos/plane_consolidation/README.md), while its strain,
  /// 0, spreads nothing.
  ///
  /// The initial state sigma'_v0 = (1 - r_u,0) gamma' d is not carried: it
  /// belongs to the soil zones, which stay where the mesh puts them (a zone
  /// outline is a mesh curve), and is set where the nodes are
  /// (set_material_state). Carried, its jump at a zone outline (r_u,0 = 1 in
  /// a backfill, 0 in the native soil) would be smeared over a cell at
  /// every transport and regeneration. Collective.
  std::vector<std::shared_ptr<dolfinx::fem::Function<double>>>
  material_state(const std::vector<double>& positions = {}) const;
  /// @brief The strains of material_state() as the storage term holds
  /// them, Psi(sigma'_v) - Psi(sigma'_v0) per cell at its vertices (the
  /// space of Psi: a node on a zone outline has one value per side, the
  /// strain jumps there; the integral of the first by the nodal rule is
  /// volume_change()) [-]. Collective.
  std::vector<std::shared_ptr<dolfinx::fem::Function<double>>> sided_strains();
  /// True if soil zones meet somewhere (the strains may jump at nodes).
  bool has_outlines() const { return _layout and _layout->size() > 1; }
  /// True if the zones of several cells meet at dof `i` (owned or ghost).
  bool on_outline(std::size_t i) const { return _node_zones[i].size() > 1; }
  /// @brief Set the state from values of material_state() at the owned
  /// dofs (one array per field, in its order), for the nodes where they are
  /// now; u_e = 0 stays on the drained boundaries. With `volume_change`
  /// (the volume_change() of the state the values came from [m^2/m]), the
  /// strains are scaled so that the state's volume change is exactly that:
  /// what the interpolation of a transfer left of an error in the total is
  /// scaled out. Collective.
  /// @return the factor applied to the strains (1 without a target)
  double set_material_state(const std::vector<std::vector<double>>& owned_values,
                            std::optional<double> volume_change = std::nullopt);
  /// @brief Continue the time integration of `other` (the same soil on
  /// another mesh of the same domain, after set_material_state()): its
  /// clock, step controller and expelled water.
  void continue_from(const PlaneConsolidation& other);
  /// Keep a copy of the state in memory / return to it (a coupled step that
  /// is retried).
  void checkpoint();
  void restore();
  /// @brief Store / restore the state for a restart, this rank's part.
  void save_state(io::StateArchive& archive, const std::string& prefix) const;
  void load_state(const io::StateArchive& archive, const std::string& prefix);
  /// The P1 space of u_e.
  std::shared_ptr<const dolfinx::fem::FunctionSpace> space() const { return _V; }
  /// The dofs with u_e = 0 (owned and ghosts).
  const std::vector<std::int32_t>& drained_dofs() const { return _drained_dofs; }
  /// Owned dofs on the boundary tagged `tag` (one boundary per node).
  const std::vector<std::int32_t>& boundary_dofs(int tag) const;
  /// @brief p' = max(sigma'_v, 0) at every dof (owned and ghosts) [Pa].
  std::vector<double> effective_stress() const;
  /// The zone of each node (P1; 0 the base soil, k + 1 the polygon k; a
  /// node on an outline belongs to the polygon), or null without zones.
  std::shared_ptr<const dolfinx::fem::Function<double>> node_zone() const { return _node_zone; }

private:
  void step_accepted(double dt) override;
  /// DG0 fields of the soil parameters by UFL name (zones), and the node zones.
  std::map<std::string, std::shared_ptr<const dolfinx::fem::Function<double>>>
  zone_fields(ufcx_function_space* (*space)(const char*), const std::string& suffix);
  /// Mean over the cells around each node of value(zone of the cell).
  std::vector<double> nodal_mean(const std::vector<int>& cell_zone,
                                 const std::function<double(int)>& value) const;
  /// The volumetric strain at dof `i` for sigma'_v = s since sigma'_v0 =
  /// s0 (the mean over the zones of the cells around it).
  double node_strain(std::size_t i, double s, double s0) const;
  /// The sigma'_v at dof `i` whose compliance integral (the mean over the
  /// zones around it) is `psi`.
  double node_stress(std::size_t i, double psi) const;
  /// u_e(t = 0) from sigma'_v0 = (1 - r_u,0) gamma' d at the nodes where
  /// they are now (0 on the drained boundaries).
  void set_initial_state_here();
  /// The volume change int (Psi - Psi_0) dA of the current u [m^2/m].
  double current_volume_change() const;
  /// The buoyant overburden at points (n, 3) [Pa].
  std::vector<double> overburden_at(const std::vector<double>& points) const;
  /// The overburden coefficient at the nodes where they are now.
  void refresh_overburden();
  std::vector<std::int32_t> index_boundaries(const dolfinx::mesh::MeshTags<std::int32_t>& facets);

  std::shared_ptr<dolfinx::fem::Form<double>> _F, _J, _expelled_form, _u_integral_form,
      _dissipated_form;
  std::vector<int> _drained_tags;
  /// owned dofs of each tagged boundary (drained or not)
  std::map<int, std::vector<std::int32_t>> _boundary_dofs;
  std::map<int, double> _expelled; ///< per drained tag [m^2/m]
  std::map<int, std::vector<double>> _expelled_by_zone; ///< per drained tag and zone [m^2/m]
  std::map<int, double> _last_flux; ///< per tag, over the last step [m^2/s per m]
  double _u_integral_initial = 0, _degree = 0;
  double _liquefied_integral = 0; ///< int gamma' d dA [Pa m^2]: the scale of u_integral_initial
  /// The degree of dissipation for int (u_e(0) - u_e) dA = `dissipated`.
  double degree_from(double dissipated) const;
  double _surface_elevation = 0;
  std::vector<std::int32_t> _drained_dofs; ///< owned and ghosts
  /// r_u,0 at every dof (owned and ghosts; averaged over the zones around
  /// it), which fixes sigma'_v0
  std::vector<double> _initial_ratio;
  /// The compression curve of each zone (0: the base soil).
  std::vector<CompressionCurve> _curves;
  /// The zones of the cells around each dof and their shares (owned and ghosts).
  std::vector<std::vector<std::pair<int, double>>> _node_zones;
  std::unique_ptr<SoilLayout> _layout;
  std::vector<int> _cell_zone; ///< local cells
  std::shared_ptr<dolfinx::fem::Function<double>> _node_zone, _overburden;
  std::unique_ptr<io::StateArchive> _checkpoint;
};

} // namespace liquepipe
