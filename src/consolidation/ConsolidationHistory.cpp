#include "consolidation/ConsolidationHistory.h"

#include <algorithm>
#include <cassert>
#include <sstream>
#include <stdexcept>
#include <string>

namespace liquepipe
{

ConsolidationHistory::ConsolidationHistory(MPI_Comm comm,
                                           const ConsolidationParameters& parameters,
                                           double start_time)
    : _solver(std::make_unique<Reconsolidation1D>(comm, parameters)),
      _start(start_time)
{
  if (!(start_time >= 0))
    throw std::invalid_argument("consolidation start time must be >= 0 s");
  // Up to the start: stepped while the sand re-consolidates, then held (p'
  // is final: a start time far beyond the re-consolidation costs nothing);
  // still under way after 50 000 steps, refused rather than stepped for
  // minutes before the run's first step.
  _solver->advance_or_hold(start_time, "consolidation.start_time");
  _z = _solver->node_depths();
  record();
}

void ConsolidationHistory::record()
{
  std::vector<double> p(_z.size());
  _solver->mean_effective_stress(std::span<const double>(_z), p);
  _snapshots.push_back(
      {_solver->time() - _start, std::move(p), _solver->nodal_excess_pore_pressure()});
}

void ConsolidationHistory::advance_to(double t)
{
  const double target = _start + t;
  while (_solver->time() < target * (1 - 1e-14))
  {
    // Fully re-consolidated: p' is final, no more steps (a start time or a
    // run far beyond the end of the re-consolidation costs nothing).
    if (_solver->fully_reconsolidated())
    {
      _solver->hold_until(target);
      record();
      break;
    }
    _solver->advance_one_step(target);
    ++_steps;
    record();
  }
}

double ConsolidationHistory::mean_effective_stress(double z, double t) const
{
  return at(z, t, &Snapshot::p_eff);
}

double ConsolidationHistory::excess_pore_pressure(double z, double t) const
{
  return at(z, t, &Snapshot::u_e);
}

double ConsolidationHistory::at(double z, double t,
                                std::vector<double> Snapshot::*field) const
{
  // Bracketing snapshots in time.
  auto it = std::lower_bound(_snapshots.begin(), _snapshots.end(), t,
                             [](const Snapshot& s, double t) { return s.t < t; });
  if (it == _snapshots.end())
  {
    // (relative times are differences from the start time: their
    // round-off grows with it)
    if (t > _snapshots.back().t + 1e-12 * (_snapshots.back().t + _start) + 1e-12)
      throw std::logic_error("ConsolidationHistory: time " + std::to_string(t)
                             + " s not reached yet");
    it = _snapshots.end() - 1;
  }
  auto at_depth = [&](const std::vector<double>& p)
  { return interpolate_profile(_z, p, z); };
  if (it == _snapshots.begin() or it->t == t)
    return at_depth((*it).*field);
  auto prev = it - 1;
  const double s = (t - prev->t) / (it->t - prev->t);
  return (1 - s) * at_depth((*prev).*field) + s * at_depth((*it).*field);
}

void ConsolidationHistory::save_state(io::StateArchive& a, const std::string& prefix) const
{
  _solver->save_state(a, prefix + "solver.");
  a.put(prefix + "steps", double(_steps));
  std::vector<double> t;
  for (std::size_t k = 0; k < _snapshots.size(); ++k)
  {
    t.push_back(_snapshots[k].t);
    a.put(prefix + "snapshot" + std::to_string(k) + ".p_eff", _snapshots[k].p_eff);
    a.put(prefix + "snapshot" + std::to_string(k) + ".u_e", _snapshots[k].u_e);
  }
  a.put(prefix + "snapshot_times", t);
}

void ConsolidationHistory::load_state(const io::StateArchive& a, const std::string& prefix)
{
  _solver->load_state(a, prefix + "solver.");
  _steps = int(a.scalar(prefix + "steps"));
  const auto& t = a.array(prefix + "snapshot_times");
  _snapshots.clear();
  for (std::size_t k = 0; k < t.size(); ++k)
    _snapshots.push_back(
        {t[k], a.array(prefix + "snapshot" + std::to_string(k) + ".p_eff", _z.size()),
         a.array(prefix + "snapshot" + std::to_string(k) + ".u_e", _z.size())});
}

void ConsolidationHistory::discard_before(double t)
{
  auto it = std::lower_bound(_snapshots.begin(), _snapshots.end(), t,
                             [](const Snapshot& s, double t) { return s.t < t; });
  if (it != _snapshots.begin())
    _snapshots.erase(_snapshots.begin(), it - 1);
}

} // namespace liquepipe
