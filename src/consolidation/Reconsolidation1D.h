// liquepipe — 1D nonlinear post-liquefaction re-consolidation (Eqs. 10–14).
#pragma once

#include "consolidation/ConsolidationSolver.h"
#include "format/StateArchive.h"

#include "common/dolfinx_fwd.h"

#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <mpi.h>

namespace liquepipe
{
/// @brief Piecewise-linear interpolation of nodal values at depth z [m],
/// clamped to the nodes' range. @pre z_nodes sorted ascending, same size.
double interpolate_profile(std::span<const double> z_nodes,
                           std::span<const double> values, double z);

/// @brief Nodal profile of the consolidation state, ordered by depth.
struct ConsolidationProfile
{
  std::vector<double> z, u_e, sigma_v_eff, p_eff, void_ratio, permeability,
      oedometer_stiffness;
};

/// @brief 1D re-consolidation solver: Eq. (11) in conservative form with
/// Eq. (12) integrated in closed form, backward Euler, Newton with the exact
/// UFL Jacobian, adaptive steps. Depth z is positive downwards, 0 <= z <= H.
///
/// The mesh lives on `comm`: MPI_COMM_WORLD for the stand-alone `consolidate`
/// command, MPI_COMM_SELF when a 2D solver embeds it (redundant on each rank,
/// the problem is tiny). Queries are answered on every rank from a gathered
/// copy of the nodal values, so they need no communication.
class Reconsolidation1D : public ConsolidationSolver
{
public:
  /// @brief Build mesh, spaces, forms and solver; sets u_e(z,0) = r_u gamma' z.
  Reconsolidation1D(MPI_Comm comm, const ConsolidationParameters& parameters);
  ~Reconsolidation1D();
  Reconsolidation1D(const Reconsolidation1D&) = delete;
  Reconsolidation1D& operator=(const Reconsolidation1D&) = delete;

  /// @brief True once the layer has fully re-consolidated (the base class's
  /// criterion, max u_e(z, 0) at the nodes).
  bool fully_reconsolidated() const override;

  /// @brief Store the state (u_e and its history, the step controller, the
  /// accumulated diagnostics), this rank's part, under `prefix`.
  void save_state(io::StateArchive& archive, const std::string& prefix) const;
  /// @brief Continue from a state stored by save_state() (same parameters).
  void load_state(const io::StateArchive& archive, const std::string& prefix);

  /// @brief Excess pore pressure u_e(z) [Pa] at depth z [m] (clamped to the layer).
  double excess_pore_pressure(double z) const;

  /// @brief Mean effective stress p'(z) = -Delta u_e (Eq. 10) [Pa].
  double mean_effective_stress(double z) const;

  /// @brief Vectorised p'(z) for many depths (e.g. all 2D mesh nodes).
  void mean_effective_stress(std::span<const double> z,
                             std::span<double> p_eff) const;

  /// @brief Full nodal profile (collective: evaluates the constitutive laws
  /// and refreshes output_fields()).
  ConsolidationProfile profile();

  /// @brief P1 fields on the 1D mesh for XDMF output, as of the last
  /// profile() call: u_e, sigma_v_eff, p_eff, void_ratio, permeability,
  /// oedometer_stiffness (SI).
  std::vector<std::shared_ptr<const dolfinx::fem::Function<double>>>
  output_fields() const;

  /// Surface settlement [m] from the change of e: int ln((1+e0)/(1+e)) dz.
  double settlement() const { return _settlement; }
  /// Small-strain settlement [m]: int (e0 - e)/(1 + e0) dz.
  double settlement_small_strain() const { return _settlement_small; }
  /// Water volume per unit area expelled through the top since t = 0 [m].
  double expelled_water() const { return _expelled_water; }
  /// Average degree of dissipation U = 1 - int u_e dz / int u_e(t=0) dz [-].
  double degree_of_dissipation() const { return _degree; }
  /// Largest u_e in the layer [Pa].
  double max_excess_pore_pressure() const override;
  /// Smallest u_e in the layer [Pa].
  double min_excess_pore_pressure() const;

  /// Node depths of the gathered profile [m], ordered.
  const std::vector<double>& node_depths() const { return _z_nodes; }
  /// Nodal u_e of the gathered profile [Pa], same order.
  const std::vector<double>& nodal_excess_pore_pressure() const
  {
    return _u_nodes;
  }

private:
  /// Geometric grading: cell sizes grow by a constant ratio from the
  /// drained top (steep gradients early on) to the base.
  void grade_mesh();
  /// Node depths gathered once, sorted (the ordering of owned dofs is fixed).
  void order_nodes();
  /// Output fields, filled by compiled UFL expressions (one source of truth
  /// for the constitutive laws).
  void create_output_fields(const Coefficients& coefficients, const Constants& constants);

  void step_accepted(double dt) override;
  void update_diagnostics(double dt_step);
  void gather_nodal_values();
  /// Owned values of a P1 function on all ranks, ordered by depth.
  std::vector<double> gather(const dolfinx::fem::Function<double>& f) const;
  double interpolate(const std::vector<double>& values, double z) const;

  std::shared_ptr<dolfinx::fem::Form<double>> _F, _J, _settlement_form, _settlement_small_form,
      _u_integral_form;
  std::vector<std::int32_t> _top_dofs; // owned top (drained) dofs on this rank
  double _settlement = 0, _settlement_small = 0, _expelled_water = 0,
         _degree = 0, _u_integral_initial = 0;
  std::vector<double> _z_nodes, _u_nodes, _u_initial_nodes;
  std::vector<int> _gather_counts, _gather_displs;
  std::vector<std::size_t> _order; // gathered index -> depth order
};

} // namespace liquepipe
