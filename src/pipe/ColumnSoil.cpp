#include "pipe/ColumnSoil.h"

#include "common/Clock.h"
#include "flow/FlowSolver.h"
#include "format/StateArchive.h"

#include <dolfinx/fem/Function.h>

namespace liquepipe
{

NoSoil::NoSoil(const EnhancedBinghamParameters& rheology, double surface_elevation)
    : _rheology(rheology), _surface_elevation(surface_elevation)
{
}

std::string NoSoil::describe() const
{
  return "Re-consolidation model: none (consolidation.enabled = false): p' = 0, the liquefied "
         "tau_y^0 and eta^0 throughout the run";
}

void NoSoil::fill_rheology(double, FlowSolver& flow, dolfinx::fem::Function<double>& p_eff,
                           LoopTimings& timings)
{
  const auto t0 = Clock::now();
  _rheology.fill([](double) { return 0.0; }, _surface_elevation, flow.viscosity(),
                 flow.yield_stress(), &p_eff);
  timings.rheology += seconds_since(t0);
}

void NoSoil::probe(StepRecord& record, const PipeLocation&, double, double)
{
  record.p_eff_pipe = 0; // (and no excess pore pressure)
}

ColumnSoil::ColumnSoil(const ConsolidationParameters& soil,
                       const EnhancedBinghamParameters& rheology, double surface_elevation,
                       double start_time)
    : _rheology(rheology), _surface_elevation(surface_elevation), _soil(soil),
      _history(std::make_unique<ConsolidationHistory>(MPI_COMM_SELF, soil, start_time))
{
}

std::string ColumnSoil::describe() const
{
  return _soil.describe() + "\nRe-consolidation model: column (the paper's 1D p'(z, t))";
}

void ColumnSoil::advance(double t, LoopTimings& timings)
{
  const auto t0 = Clock::now();
  _history->advance_to(t);
  timings.consolidation += seconds_since(t0);
}

void ColumnSoil::fill_rheology(double t, FlowSolver& flow, dolfinx::fem::Function<double>& p_eff,
                               LoopTimings& timings)
{
  advance(t, timings);
  const auto t0 = Clock::now();
  _rheology.fill([&](double z) { return _history->mean_effective_stress(z, t); },
                 _surface_elevation, flow.viscosity(), flow.yield_stress(), &p_eff);
  timings.rheology += seconds_since(t0);
}

double ColumnSoil::pipe_effective_stress(double t, double, const PipeLocation& pipe,
                                         LoopTimings& timings)
{
  const double z = _surface_elevation - pipe.centre[1];
  advance(t, timings);
  return _history->mean_effective_stress(z, t);
}

void ColumnSoil::probe(StepRecord& record, const PipeLocation& pipe, double t, double)
{
  // At the pipe centre's depth; u_e at the crown and the invert a radius
  // above and below it (the column has no other variation).
  const double z = _surface_elevation - pipe.centre[1];
  const double r = pipe.radius;
  record.p_eff_pipe = _history->mean_effective_stress(z, t);
  record.u_e_pipe_top = _history->excess_pore_pressure(z - r, t);
  record.u_e_pipe_invert = _history->excess_pore_pressure(z + r, t);
  const double side = _history->excess_pore_pressure(z, t);
  record.u_e_pipe_springline = {side, side};
}

void ColumnSoil::save_state(io::StateArchive& archive) const
{
  _history->save_state(archive, "consolidation.");
}

void ColumnSoil::load_state(const io::StateArchive& archive)
{
  _history->load_state(archive, "consolidation.");
}

} // namespace liquepipe
