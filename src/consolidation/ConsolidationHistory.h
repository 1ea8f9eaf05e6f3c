// liquepipe — the 1D re-consolidation as a function of depth and time for a
// coupled run: the solver advances with its own adaptive steps and every
// accepted state is kept, so p'(z, t) can be read at any time already
// reached (a rejected coupled step may go back in time).
#pragma once

#include "consolidation/Reconsolidation1D.h"

#include <memory>
#include <vector>

namespace liquepipe
{

/// @brief p'(z, t) from a Reconsolidation1D, piecewise linear in z (nodes)
/// and in t (between the solver's accepted steps). The consolidation clock
/// is offset: simulation time t corresponds to consolidation time
/// start_time + t (the sand may already have re-consolidated for a while
/// when the pipe starts, paper Appendix II).
class ConsolidationHistory
{
public:
  /// @param[in] comm communicator of the 1D solver (MPI_COMM_SELF in a 2D run)
  /// @param[in] start_time consolidation time at simulation time 0 [s]
  ConsolidationHistory(MPI_Comm comm, const ConsolidationParameters& parameters,
                       double start_time);

  /// @brief Make p'(., t) available (advances the solver if needed).
  void advance_to(double t);

  /// @brief Mean effective stress p'(z, t) [Pa], Eq. (10).
  /// @pre t within the times reached (advance_to)
  double mean_effective_stress(double z, double t) const;

  /// @brief Excess pore pressure u_e(z, t) [Pa].
  /// @pre t within the times reached (advance_to)
  double excess_pore_pressure(double z, double t) const;

  /// @brief Forget the states before t (memory; t stays available).
  void discard_before(double t);

  /// @brief Store the solver state and the kept snapshots under `prefix`.
  void save_state(io::StateArchive& archive, const std::string& prefix) const;
  /// @brief Continue from a state stored by save_state().
  void load_state(const io::StateArchive& archive, const std::string& prefix);
  /// Consolidation time at simulation time 0 [s].
  double start_time() const { return _start; }
  /// Accepted consolidation steps so far.
  int steps() const { return _steps; }
  /// The solver (e.g. for its parameters and diagnostics).
  const Reconsolidation1D& solver() const { return *_solver; }

private:
  struct Snapshot
  {
    double t;                   // simulation time
    std::vector<double> p_eff;  // at the nodes
    std::vector<double> u_e;    // at the nodes
  };
  std::unique_ptr<Reconsolidation1D> _solver;
  double _start;
  std::vector<double> _z;
  std::vector<Snapshot> _snapshots;
  int _steps = 0;
  void record();
  /// Linear in time between the bracketing snapshots of `field`.
  double at(double z, double t, std::vector<double> Snapshot::*field) const;
};

} // namespace liquepipe
