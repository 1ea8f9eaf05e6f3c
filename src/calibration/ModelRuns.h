// liquepipe — runs of a model spread over groups of MPI ranks: the
// scheduler behind `study` and `calibrate`. It knows nothing of the model:
// the caller says how to run case b on a group.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <mpi.h>

namespace liquepipe::calibration
{

/// @brief Groups of ranks for independent runs (an MPI_Comm_split of
/// `comm` into groups of `group_size` consecutive ranks).
struct RankGroups
{
  /// @throws std::runtime_error if group_size does not divide the ranks
  RankGroups(MPI_Comm comm, int group_size);
  ~RankGroups();
  RankGroups(const RankGroups&) = delete;
  RankGroups& operator=(const RankGroups&) = delete;
  MPI_Comm world = MPI_COMM_NULL; ///< the communicator that was split
  MPI_Comm comm = MPI_COMM_NULL;  ///< this rank's group
  int count = 1;                  ///< number of groups
  int index = 0;                  ///< this rank's group
  int size = 1;                   ///< ranks per group
  bool leader = true;             ///< rank 0 of its group
  /// The group that runs case b: b mod count (round robin, fixed: the same
  /// cases on the same groups every time).
  int owner(std::size_t b) const { return int(b % std::size_t(count)); }
};

/// What one model run gave (on its group's leader; the other ranks of the
/// group return a default one).
struct RunOutcome
{
  std::vector<double> values; ///< the model's output (e.g. a curve), `length` long
  int code = 0;               ///< 0: completed; a command's exit code otherwise
  double wall = 0;            ///< [s]
  std::string message;        ///< why it failed
};

/// @brief Run `count` cases over the groups and give every rank all of
/// their outcomes. Case b runs on group owner(b), collective on that group;
/// `run(b, group_comm)` returns its outcome on the group's leader. Values of
/// a case are `length` numbers (NaN-padded if a run returns fewer).
/// Collective on groups.world.
std::vector<RunOutcome>
run_batch(const RankGroups& groups, std::size_t count, std::size_t length,
          const std::function<RunOutcome(std::size_t b, MPI_Comm group)>& run);

} // namespace liquepipe::calibration
