// liquepipe — the plane soil model of a coupled run: the 2D re-consolidation
// on the flow mesh (MovingPlaneConsolidation: Eqs. 11-14 in 2D, u_e carried
// with the sand), tau_y and eta from the local p' at every node (Eqs. 4-7),
// per soil zone; its water balance in drainage.csv, its maps in maps.csv.
#pragma once

#include "pipe/MovingPlaneConsolidation.h"
#include "pipe/SoilModel.h"

#include <memory>
#include <vector>

namespace liquepipe
{

/// @brief The plane model: MovingPlaneConsolidation placed on the first
/// flow mesh and carried onto every regenerated one.
class PlaneSoil : public SoilModel
{
public:
  /// @param[in] surface_elevation y of the drained surface [m]
  /// @param[in] half the half tank (one springline, at +x)
  /// @param[in] start_time consolidation time at run time 0 [s]
  /// @throws std::invalid_argument if a zone's rheology is invalid
  PlaneSoil(const ConsolidationParameters& soil, const PlaneSoilParameters& plane,
            const EnhancedBinghamParameters& rheology, double surface_elevation, bool half,
            double start_time);
  ~PlaneSoil();

  std::string name() const override { return "plane"; }
  std::string describe() const override;
  /// (the first mesh: the re-consolidation set up on it and advanced to the
  /// start time; ConsolidationError if that fails)
  void move_to(const meshing::Domain& domain, LoopTimings& timings) override;
  void fill_rheology(double t, FlowSolver& flow, dolfinx::fem::Function<double>& p_eff,
                     LoopTimings& timings) override;
  double pipe_effective_stress(double t, double accepted, const PipeLocation& pipe,
                               LoopTimings& timings) override;
  std::optional<PipeStressChange> trial_pipe_effective_stress(const PipeLocation& pipe) const override;
  void correct_prediction(const PipeStressChange& change, double dt) override;
  /// (p_eff_pipe: the springlines' mean, the p' the step limits follow)
  void probe(StepRecord& record, const PipeLocation& pipe, double t, double dt) override;
  void commit(double t) override;
  void save_state(io::StateArchive& archive) const override;
  void load_state(const io::StateArchive& archive) override;
  int steps() const override { return consolidation().steps(); }
  void summarise(io::Summary& summary, const LoopTimings& timings) const override;
  /// (u_e and the re-consolidation's other fields but p', which the run
  /// writes itself)
  std::vector<std::pair<std::string, std::shared_ptr<const dolfinx::fem::Function<double>>>>
  output_fields() override;
  /// (drainage.csv always; maps.csv if asked for)
  void open_outputs(const SoilOutputs& outputs) override;
  void write_outputs(double t, FlowSolver& flow, dolfinx::fem::Function<double>& p_eff,
                     LoopTimings& timings) override;
  void close_outputs() override;

  /// The re-consolidation on the current mesh (after the first move_to()).
  MovingPlaneConsolidation& consolidation();
  const MovingPlaneConsolidation& consolidation() const;

private:
  /// Largest |water_balance_error| without a warning.
  static constexpr double water_balance_tolerance = 5e-3;

  /// p' at the springlines of `probes` (their mean; the half tank's one,
  /// at +x) [Pa].
  double springline_stress(const PipeProbes& probes) const;
  void write_drainage(double t);

  ConsolidationParameters _soil;
  PlaneSoilParameters _plane;
  EnhancedBingham _rheology;
  std::vector<EnhancedBingham> _zone_rheology; ///< with zones: per zone (0: the base)
  double _surface_elevation;
  bool _half;
  double _start_time;
  std::unique_ptr<MovingPlaneConsolidation> _model;
  /// p' at the springlines at the last accepted step and its rate [Pa,
  /// Pa/s] (the stress scale of a prescribed motion ahead)
  double _pipe_p_eff = 0, _pipe_p_eff_rate = 0;
  MPI_Comm _comm = MPI_COMM_NULL;
  std::unique_ptr<io::CsvTable> _maps;     ///< nodal maps
  std::unique_ptr<io::CsvTable> _drainage; ///< water balance
  bool _balance_warned = false;
};

} // namespace liquepipe
