// liquepipe — scene files (TOML): typed, range-checked access with defaults.
#pragma once

#include <filesystem>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

namespace liquepipe::io
{

/// @brief A user error in a scene file. The message names the file, the key,
/// the offending value and what is allowed.
class SceneError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

/// @brief Allowed interval for a numeric scene value, with its unit for the
/// error message.
struct Range
{
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_inclusive = true;
  bool max_inclusive = true;
  std::string unit = "";

  /// Open lower bound: value > lo
  static Range positive(std::string unit = "")
  {
    return {0.0, std::numeric_limits<double>::infinity(), false, true,
            std::move(unit)};
  }
  /// Closed lower bound: value >= lo
  static Range at_least(double lo, std::string unit = "")
  {
    return {lo, std::numeric_limits<double>::infinity(), true, true,
            std::move(unit)};
  }
  /// Closed interval [lo, hi]
  static Range between(double lo, double hi, std::string unit = "")
  {
    return {lo, hi, true, true, std::move(unit)};
  }
  bool contains(double x) const;
  std::string describe(std::string_view name) const;
};

/// @brief A parsed scene file. Every getter records the value it returns
/// (defaults included) so that the fully resolved scene can be written beside
/// the results; keys that no getter asked for are reported as unknown
/// (typically misspelt) by check_no_unknown_keys().
class Scene
{
public:
  /// @brief Read and parse a TOML scene file.
  /// @throws SceneError if the file cannot be read or is not valid TOML.
  static Scene from_file(const std::filesystem::path& file);

  /// @brief Parse TOML text (tests); `name` stands for the file in messages.
  static Scene from_string(std::string_view text, std::string name);

  /// @brief A number at dotted `key`; `fallback` is used when absent (a
  /// missing key without fallback is an error).
  double number(const std::string& key, std::optional<double> fallback,
                const Range& range);

  /// @brief A whole number at dotted `key`.
  std::int64_t integer(const std::string& key,
                       std::optional<std::int64_t> fallback,
                       const Range& range);

  /// @brief A list of numbers, each within `range`.
  std::vector<double> numbers(const std::string& key,
                              std::optional<std::vector<double>> fallback,
                              const Range& range);

  /// @brief A string that must be one of `allowed`.
  std::string choice(const std::string& key,
                     std::optional<std::string> fallback,
                     const std::vector<std::string>& allowed);

  /// @brief Free text (names, descriptions).
  std::string text(const std::string& key, std::optional<std::string> fallback);

  /// @brief A boolean.
  bool flag(const std::string& key, std::optional<bool> fallback);

  /// @brief True if the key is present in the file.
  bool has(const std::string& key) const;

  /// @brief Accept the keys under `prefixes` (tables, e.g. "soil", or dotted
  /// keys) that no getter has used as deliberately unused: they are not
  /// refused by check_no_unknown_keys() and not written to the resolved
  /// scene (e.g. a model switched off in one line keeps its tables).
  /// @return the keys accepted so, dotted, sorted (for one warning naming
  /// them all)
  std::vector<std::string> ignore(const std::vector<std::string>& prefixes);

  /// @brief Throws SceneError naming the first key that no getter used.
  void check_no_unknown_keys() const;

  /// @brief Build a SceneError message "FILE: key 'K' = V: WHAT".
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

  /// @brief The resolved scene: every value used, defaults filled in.
  const toml::table& resolved() const { return _resolved; }

  /// @brief The resolved scene as TOML text with a header comment.
  std::string resolved_text() const;

  /// @brief The file this scene came from.
  const std::string& file() const { return _file; }

private:
  Scene(toml::table table, std::string file);
  [[noreturn]] void fail_missing(const std::string& key,
                                 const std::string& expected) const;
  toml::node_view<const toml::node> lookup(const std::string& key) const;
  template <typename T>
  void record(const std::string& key, T value);
  std::string value_text(const std::string& key) const;

  toml::table _table;
  toml::table _resolved;
  std::string _file;
  std::set<std::string> _used;
  std::set<std::string> _ignored; ///< accepted unused (ignore())
};

/// @brief Read the [scene] table every scene has (name required, description
/// and source optional) and return the name.
std::string read_scene_name(Scene& scene);

} // namespace liquepipe::io
