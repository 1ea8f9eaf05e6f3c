// liquepipe — 2D (plane strain) re-consolidation of the soil's cross-section
// around a pipe: the paper's Eqs. (11)-(14) in two dimensions, removing its
// limitation (i) (a 1D pore-pressure model).
#pragma once

#include "consolidation/ConsolidationSolver.h"

#include <map>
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
/// mesh (triangles or quadrilaterals of geometry degree 1; u_e is P1) may be
/// distributed: the solver runs on the mesh's communicator.
///
/// The mean effective stress is the current vertical effective stress,
/// p' = max(sigma'_v, 0), sigma'_v = gamma' d - u_e: for a fully liquefied
/// start (r_u,0 = 1) this is the paper's p' = -Delta u_e (Eq. 10), and a
/// soil that never liquefied (r_u,0 = 0) keeps its full effective stress.
/// Where flow around an obstacle raises u_e above its start (below an
/// impervious pipe, by up to ~2 % here) sigma'_v < 0: the soil stays
/// liquefied, p' = 0.
class PlaneConsolidation : public ConsolidationSolver
{
public:
  /// @param[in] mesh the 2D soil domain (triangles)
  /// @param[in] facets facet tags of its boundary
  /// @param[in] parameters the soil, time stepping and Newton settings
  /// (`cells` and `mesh_grading` are the column model's and unused;
  /// `layer_thickness` scales the tolerances, gamma' H)
  /// @param[in] surface_elevation y of the drained surface [m]
  /// @param[in] drained_tags facet tags with u_e = 0
  /// @pre at least one facet carries a drained tag; straight-sided cells
  PlaneConsolidation(std::shared_ptr<dolfinx::mesh::Mesh> mesh,
                     const dolfinx::mesh::MeshTags<std::int32_t>& facets,
                     const ConsolidationParameters& parameters, double surface_elevation,
                     std::vector<int> drained_tags);
  ~PlaneConsolidation();

  /// Largest u_e [Pa] (collective).
  double max_excess_pore_pressure() const override;
  /// Smallest u_e [Pa] (collective).
  double min_excess_pore_pressure() const;

  /// @brief Net flux of pore water out of the domain through the facets
  /// tagged `tag` over the last step [m^2/s per metre], from the residual at
  /// the tag's nodes (the variationally consistent flux): the outflow on a
  /// drained boundary, zero to the Newton tolerance on an impervious one.
  /// Nodes shared with a drained boundary count for the drained one.
  double boundary_flux(int tag) const;
  /// Water expelled through the drained facets tagged `tag` since t = 0
  /// [m^2 per metre].
  double expelled_water(int tag) const;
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

private:
  void step_accepted(double dt) override;
  std::vector<std::int32_t> index_boundaries(const dolfinx::mesh::MeshTags<std::int32_t>& facets);

  std::shared_ptr<dolfinx::fem::Form<double>> _F, _J, _expelled_form, _u_integral_form,
      _dissipated_form;
  std::vector<int> _drained_tags;
  /// owned dofs of each tagged boundary (drained or not)
  std::map<int, std::vector<std::int32_t>> _boundary_dofs;
  std::map<int, double> _expelled; ///< per drained tag [m^2/m]
  std::map<int, double> _last_flux; ///< per tag, over the last step [m^2/s per m]
  double _u_integral_initial = 0, _degree = 0;
};

} // namespace liquepipe
