#include "calibration/ModelRuns.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace liquepipe::calibration
{

RankGroups::RankGroups(MPI_Comm c, int group_size) : world(c), size(group_size)
{
  int rank, ranks;
  MPI_Comm_rank(c, &rank);
  MPI_Comm_size(c, &ranks);
  if (group_size < 1 or group_size > ranks or ranks % group_size != 0)
    throw std::runtime_error("--group-size " + std::to_string(group_size)
                             + ": must divide the number of MPI ranks ("
                             + std::to_string(ranks) + ") (ranks per case)");
  count = ranks / group_size;
  index = rank / group_size;
  MPI_Comm_split(c, index, rank, &comm);
  int grank;
  MPI_Comm_rank(comm, &grank);
  leader = grank == 0;
}

RankGroups::~RankGroups()
{
  if (comm != MPI_COMM_NULL)
    MPI_Comm_free(&comm);
}

std::vector<RunOutcome>
run_batch(const RankGroups& g, std::size_t count, std::size_t length,
          const std::function<RunOutcome(std::size_t, MPI_Comm)>& run)
{
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<RunOutcome> mine(count);
  for (std::size_t b = 0; b < count; ++b)
    if (g.owner(b) == g.index)
      mine[b] = run(b, g.comm);

  // Numbers by sums over all ranks (only the owner's leader contributes).
  std::vector<double> values(count * length, 0.0), codes(count, 0.0), walls(count, 0.0);
  for (std::size_t b = 0; b < count; ++b)
    if (g.owner(b) == g.index and g.leader)
    {
      for (std::size_t k = 0; k < length; ++k)
        values[b * length + k] = k < mine[b].values.size() ? mine[b].values[k] : nan;
      codes[b] = mine[b].code;
      walls[b] = mine[b].wall;
    }
  MPI_Allreduce(MPI_IN_PLACE, values.data(), int(values.size()), MPI_DOUBLE, MPI_SUM, g.world);
  MPI_Allreduce(MPI_IN_PLACE, codes.data(), int(codes.size()), MPI_DOUBLE, MPI_SUM, g.world);
  MPI_Allreduce(MPI_IN_PLACE, walls.data(), int(walls.size()), MPI_DOUBLE, MPI_SUM, g.world);

  // Messages: from each owner's leader to everyone.
  std::vector<RunOutcome> all(count);
  for (std::size_t b = 0; b < count; ++b)
  {
    const int root = g.owner(b) * g.size;
    std::string msg = mine[b].message;
    int len = int(msg.size());
    MPI_Bcast(&len, 1, MPI_INT, root, g.world);
    msg.resize(len);
    MPI_Bcast(msg.data(), len, MPI_CHAR, root, g.world);
    all[b].values.assign(values.begin() + b * length, values.begin() + (b + 1) * length);
    all[b].code = int(codes[b]);
    all[b].wall = walls[b];
    all[b].message = std::move(msg);
  }
  return all;
}

} // namespace liquepipe::calibration
