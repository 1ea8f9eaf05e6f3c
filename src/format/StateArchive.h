// liquepipe — named arrays of a solver state, for checkpoints and restarts.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <vector>

#include <mpi.h>

namespace liquepipe::io
{

/// @brief Named arrays of doubles: the state of a run on one MPI rank (each
/// rank writes its own file). Arrays of the mesh (flow state) are stored by
/// partition-independent keys (put_distributed), so a restart may
/// partition the regenerated mesh differently. Binary, exact (no rounding).
class StateArchive
{
public:
  /// @brief Store an array (replacing one of the same name).
  void put(const std::string& name, std::span<const double> values);
  /// @brief Store one number.
  void put(const std::string& name, double value);
  /// @brief An array; throws std::runtime_error naming it if absent.
  const std::vector<double>& array(const std::string& name) const;
  /// @brief An array of a required size; throws naming both sizes otherwise.
  const std::vector<double>& array(const std::string& name, std::size_t size) const;
  /// @brief One number; throws if absent or not of size 1.
  double scalar(const std::string& name) const;
  /// @brief Store this rank's owned entries of a distributed array under
  /// global keys that do not depend on the mesh partition (e.g. gmsh node
  /// and cell numbers), `block` values per key: a restart reads them back on
  /// any partition of the same mesh (get_distributed).
  /// @param[in] values block values per key, in the order of `keys`
  void put_distributed(const std::string& name, std::span<const double> values,
                       std::span<const std::int64_t> keys, int block);
  /// @brief The entries of a distributed array for this rank's `keys`
  /// (owned and ghost), gathered from what every rank stored with
  /// put_distributed. Collective. Throws if a key is missing (another mesh).
  std::vector<double> get_distributed(MPI_Comm comm, const std::string& name,
                                      std::span<const std::int64_t> keys,
                                      int block) const;
  /// @brief True if `name` is stored.
  bool has(const std::string& name) const { return _data.count(name) > 0; }

  /// @brief Write to `file` through a temporary file renamed over it (a
  /// kill while writing leaves the previous file intact).
  void save(const std::filesystem::path& file) const;
  /// @brief Read a file written by save(); throws naming the file if it is
  /// missing, truncated or not a checkpoint.
  static StateArchive load(const std::filesystem::path& file);

private:
  std::map<std::string, std::vector<double>> _data;
  std::filesystem::path _source; // file it was loaded from (for messages)
};

} // namespace liquepipe::io
