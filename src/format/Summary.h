// liquepipe — summary.toml: the one writer of every command's summary, a
// toml::table serialised by toml++ (strings escaped by it, numbers exact).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <mpi.h>
#include <toml++/toml.h>

namespace liquepipe::io
{

/// @brief Key-value results of a command, written as TOML. Keys may be
/// dotted ("pipe.arrest_time"): the parts are nested tables. Floats are
/// written with 17 significant digits by toml++, so they read back as the
/// same double; NaN and infinities as TOML's nan and inf.
class Summary
{
public:
  Summary& set(std::string_view key, double value);
  Summary& set(std::string_view key, std::int64_t value);
  Summary& set(std::string_view key, int value) { return set(key, std::int64_t(value)); }
  Summary& set(std::string_view key, bool value);
  Summary& set(std::string_view key, std::string_view value);
  Summary& set(std::string_view key, const char* value) { return set(key, std::string_view(value)); }
  Summary& set(std::string_view key, const std::vector<double>& values);
  Summary& set(std::string_view key, const std::vector<std::string>& values);
  /// @brief A table built elsewhere under `key` (e.g. per fitted parameter).
  Summary& set(std::string_view key, toml::table table);

  const toml::table& table() const { return _table; }
  /// The TOML text, with `comment` lines ("# ...") first.
  std::string text(const std::vector<std::string>& comment = {}) const;
  /// @brief Write the text to `file` on rank 0 (through a temporary name and
  /// a rename, so a reader never sees half a file).
  void write(MPI_Comm comm, const std::filesystem::path& file,
             const std::vector<std::string>& comment = {}) const;

private:
  toml::table _table;
  toml::table& parent_of(std::string_view key, std::string& leaf);
  template <typename V>
  Summary& put(std::string_view key, V&& value);
};

} // namespace liquepipe::io
