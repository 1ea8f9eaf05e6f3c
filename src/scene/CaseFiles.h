// liquepipe — the files of studies and calibrations: TOML read with the
// line of a syntax error, refusals naming file and key, scenes derived from
// a base scene by dotted keys, and the numbers of a summary.toml.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <toml++/toml.h>

namespace liquepipe::io
{

/// @brief Parse a TOML file; a syntax error names the file and the line.
toml::table read_toml(const std::filesystem::path& file);

/// @brief Refuse a study/calibration file: "FILE: key 'KEY': WHAT".
[[noreturn]] void refuse(const std::filesystem::path& file, const std::string& key,
                         const std::string& what);

/// @brief `value` (a path written in `file`) relative to `file`'s folder
/// unless absolute.
std::filesystem::path relative_to(const std::filesystem::path& file, const std::string& value);

/// @brief Refuse `key` (at `where` in `file`) unless it is a dotted scene key.
void require_dotted(const std::filesystem::path& file, const std::string& where,
                    const std::string& key, const std::string& example);

/// @brief Set `key` ("table.sub.leaf") in `t` to `value`, creating tables as
/// needed. A whole floating-point number stays an integer where `t` has an
/// integer (and an integer becomes floating where `t` has a float), so the
/// scene readers see the type they expect.
/// @throws std::runtime_error if the path runs through a non-table value
void set_key(toml::table& t, const std::string& key, const toml::node& value);

/// @brief The numbers of a summary.toml (top-level keys), in file order;
/// empty if the file is missing or unreadable.
std::vector<std::pair<std::string, double>> summary_numbers(const std::filesystem::path& file);

/// @brief "a, b, c".
std::string join(const std::vector<std::string>& items);

/// @brief For each entry of the table `name` of a study or calibration file
/// (each a dotted scene key, e.g. "rheology.viscosity_gain"):
/// f(key, where, node), `where` the entry as messages name it
/// (name."key"). Refuses a missing or empty table with `missing`, and an
/// undotted key.
template <typename F>
void for_each_dotted_key(const std::filesystem::path& file, const toml::table& t,
                         const std::string& name, const std::string& missing, F&& f)
{
  const toml::table* table = t[name].as_table();
  if (!table or table->empty())
    refuse(file, name, missing);
  for (auto&& [k, v] : *table)
  {
    const std::string key(k.str());
    const std::string where = name + ".\"" + key + "\"";
    require_dotted(file, where, key, "rheology.viscosity_gain");
    f(key, where, v);
  }
}

} // namespace liquepipe::io
