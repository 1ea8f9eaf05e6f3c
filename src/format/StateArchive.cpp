#include "format/StateArchive.h"

#include <cstdint>
#include <cstring>
#include <fstream>
#include <algorithm>
#include <stdexcept>
#include <unordered_map>

namespace liquepipe::io
{

namespace
{
constexpr char magic[8] = {'L', 'Q', 'P', 'S', 'T', 'A', 'T', '1'};
}

void StateArchive::put(const std::string& name, std::span<const double> values)
{
  _data[name].assign(values.begin(), values.end());
}

void StateArchive::put(const std::string& name, double value)
{
  _data[name] = {value};
}

const std::vector<double>& StateArchive::array(const std::string& name) const
{
  auto it = _data.find(name);
  if (it == _data.end())
    throw std::runtime_error("checkpoint " + _source.string() + ": no entry '" + name
                             + "' (written by another version of liquepipe?)");
  return it->second;
}

const std::vector<double>& StateArchive::array(const std::string& name,
                                               std::size_t size) const
{
  const auto& a = array(name);
  if (a.size() != size)
    throw std::runtime_error(
        "checkpoint " + _source.string() + ": '" + name + "' has "
        + std::to_string(a.size()) + " values, this run has " + std::to_string(size)
        + " (restart with the scene, version and number of MPI ranks of the run "
          "that wrote it)");
  return a;
}

double StateArchive::scalar(const std::string& name) const { return array(name, 1)[0]; }

void StateArchive::put_distributed(const std::string& name,
                                   std::span<const double> values,
                                   std::span<const std::int64_t> keys, int block)
{
  if (values.size() != keys.size() * std::size_t(block))
    throw std::logic_error("StateArchive::put_distributed: sizes of '" + name
                           + "' do not match");
  std::vector<double> k(keys.begin(), keys.end()); // exact below 2^53
  _data[name + ".keys"] = std::move(k);
  _data[name].assign(values.begin(), values.end());
}

std::vector<double> StateArchive::get_distributed(MPI_Comm comm, const std::string& name,
                                                  std::span<const std::int64_t> keys,
                                                  int block) const
{
  const auto& my_keys = array(name + ".keys");
  const auto& my_values = array(name, my_keys.size() * block);
  int ranks;
  MPI_Comm_size(comm, &ranks);
  int n = int(my_keys.size());
  std::vector<int> counts(ranks), offsets(ranks + 1, 0);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int r = 0; r < ranks; ++r)
    offsets[r + 1] = offsets[r] + counts[r];
  std::vector<double> all_keys(offsets[ranks]), all_values(std::size_t(offsets[ranks]) * block);
  MPI_Allgatherv(my_keys.data(), n, MPI_DOUBLE, all_keys.data(), counts.data(),
                 offsets.data(), MPI_DOUBLE, comm);
  std::vector<int> vcounts(ranks), voffsets(ranks);
  for (int r = 0; r < ranks; ++r)
  {
    vcounts[r] = counts[r] * block;
    voffsets[r] = offsets[r] * block;
  }
  MPI_Allgatherv(my_values.data(), n * block, MPI_DOUBLE, all_values.data(),
                 vcounts.data(), voffsets.data(), MPI_DOUBLE, comm);
  std::unordered_map<std::int64_t, std::size_t> where;
  where.reserve(all_keys.size());
  for (std::size_t i = 0; i < all_keys.size(); ++i)
    where.emplace(std::int64_t(all_keys[i]), i);
  std::vector<double> out(keys.size() * block);
  int missing = 0;
  for (std::size_t i = 0; i < keys.size(); ++i)
  {
    auto it = where.find(keys[i]);
    if (it == where.end())
    {
      ++missing;
      continue;
    }
    std::copy_n(all_values.begin() + it->second * block, block, out.begin() + i * block);
  }
  MPI_Allreduce(MPI_IN_PLACE, &missing, 1, MPI_INT, MPI_SUM, comm);
  if (missing > 0)
    throw std::runtime_error("checkpoint " + _source.string() + ": '" + name + "': "
                             + std::to_string(missing)
                             + " entries of this mesh are not in it (written for "
                               "another mesh or scene?)");
  return out;
}

void StateArchive::save(const std::filesystem::path& file) const
{
  const std::filesystem::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out)
      throw std::runtime_error("cannot write the checkpoint '" + tmp.string() + "'");
    out.write(magic, sizeof magic);
    const std::uint64_t n = _data.size();
    out.write(reinterpret_cast<const char*>(&n), sizeof n);
    for (const auto& [name, values] : _data)
    {
      const std::uint64_t len = name.size(), size = values.size();
      out.write(reinterpret_cast<const char*>(&len), sizeof len);
      out.write(name.data(), std::streamsize(len));
      out.write(reinterpret_cast<const char*>(&size), sizeof size);
      out.write(reinterpret_cast<const char*>(values.data()),
                std::streamsize(size * sizeof(double)));
    }
    out.flush();
    if (!out)
      throw std::runtime_error("writing the checkpoint '" + tmp.string() + "' failed");
  }
  std::filesystem::rename(tmp, file);
}

StateArchive StateArchive::load(const std::filesystem::path& file)
{
  std::ifstream in(file, std::ios::binary);
  if (!in)
    throw std::runtime_error("cannot read the checkpoint '" + file.string() + "'");
  auto fail = [&]()
  {
    return std::runtime_error("'" + file.string()
                              + "' is not a complete liquepipe checkpoint");
  };
  char head[sizeof magic];
  if (!in.read(head, sizeof head) or std::memcmp(head, magic, sizeof magic) != 0)
    throw fail();
  StateArchive a;
  a._source = file;
  std::uint64_t n;
  if (!in.read(reinterpret_cast<char*>(&n), sizeof n) or n > (1u << 20))
    throw fail();
  for (std::uint64_t k = 0; k < n; ++k)
  {
    std::uint64_t len, size;
    if (!in.read(reinterpret_cast<char*>(&len), sizeof len) or len > 4096)
      throw fail();
    std::string name(len, '\0');
    if (!in.read(name.data(), std::streamsize(len))
        or !in.read(reinterpret_cast<char*>(&size), sizeof size) or size > (1ull << 34))
      throw fail();
    std::vector<double> values(size);
    if (!in.read(reinterpret_cast<char*>(values.data()),
                 std::streamsize(size * sizeof(double))))
      throw fail();
    a._data[name] = std::move(values);
  }
  return a;
}

} // namespace liquepipe::io
