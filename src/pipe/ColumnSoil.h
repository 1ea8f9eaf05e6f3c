// liquepipe — soil models whose p' depends on depth only: none (p' = 0) and
// the paper's column, the 1D re-consolidation p'(z, t) (Eqs. 10-14) with
// tau_y, eta at every node from p' at its current depth (Eqs. 4-7).
#pragma once

#include "consolidation/ConsolidationHistory.h"
#include "pipe/SoilModel.h"

#include <memory>

namespace liquepipe
{

/// @brief No re-consolidation (consolidation.enabled = false): p' = 0, the
/// liquefied tau_y^0 and eta^0 everywhere and at all times.
class NoSoil : public SoilModel
{
public:
  /// @param[in] surface_elevation y of the surface [m] (depth 0)
  NoSoil(const EnhancedBinghamParameters& rheology, double surface_elevation);

  std::string name() const override { return "none"; }
  std::string describe() const override;
  void move_to(const meshing::Domain&, LoopTimings&) override {}
  void fill_rheology(double t, FlowSolver& flow, dolfinx::fem::Function<double>& p_eff,
                     LoopTimings& timings) override;
  double pipe_effective_stress(double, double, const PipeLocation&, LoopTimings&) override
  {
    return 0.0;
  }
  void probe(StepRecord& record, const PipeLocation& pipe, double t, double dt) override;
  void commit(double) override {}
  void save_state(io::StateArchive&) const override {}
  void load_state(const io::StateArchive&) override {}
  int steps() const override { return 0; }

private:
  EnhancedBingham _rheology;
  double _surface_elevation;
};

/// @brief The column model: ConsolidationHistory's p'(z, t) and u_e(z, t),
/// z the depth below the surface; the 1D solver on MPI_COMM_SELF (every
/// rank steps the same column).
class ColumnSoil : public SoilModel
{
public:
  /// @param[in] surface_elevation y of the surface [m] (depth 0)
  /// @param[in] start_time consolidation time at run time 0 [s]
  /// @throws ConsolidationError if the re-consolidation up to `start_time` fails
  ColumnSoil(const ConsolidationParameters& soil, const EnhancedBinghamParameters& rheology,
             double surface_elevation, double start_time);

  std::string name() const override { return "column"; }
  std::string describe() const override;
  void move_to(const meshing::Domain&, LoopTimings&) override {}
  void fill_rheology(double t, FlowSolver& flow, dolfinx::fem::Function<double>& p_eff,
                     LoopTimings& timings) override;
  double pipe_effective_stress(double t, double accepted, const PipeLocation& pipe,
                               LoopTimings& timings) override;
  void probe(StepRecord& record, const PipeLocation& pipe, double t, double dt) override;
  void commit(double t) override { _history->discard_before(t); }
  void save_state(io::StateArchive& archive) const override;
  void load_state(const io::StateArchive& archive) override;
  int steps() const override { return _history->steps(); }

private:
  /// p'(., t) available (the solver advanced if needed), timed.
  void advance(double t, LoopTimings& timings);
  EnhancedBingham _rheology;
  double _surface_elevation;
  ConsolidationParameters _soil;
  std::unique_ptr<ConsolidationHistory> _history;
};

} // namespace liquepipe
