// liquepipe — a study file (`liquepipe study`): one base scene of a
// command and some of its keys varied (lists side by side, ranges, or a
// grid over all of them), read and checked before any case runs.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace liquepipe::io
{

/// One varied key and its values (numbers, or strings / booleans, or lists).
struct Variation
{
  std::string key;
  toml::array values;
  /// The i-th value as study.csv writes it (a list: its entries joined by spaces).
  std::string label(std::size_t i) const;
};

/// Everything a study file says, checked.
struct StudySpec
{
  std::string name, command;
  std::filesystem::path scene;
  bool grid = false;
  std::vector<Variation> vary;
  /// Per case: the index of each variation's value.
  std::vector<std::vector<std::size_t>> cases;
};

/// @brief Read and check a study file; every refusal names the file and key.
StudySpec read_study(const std::filesystem::path& file);

/// @brief The base scene with case c's values set (tables created as
/// needed; a whole number stays an integer where the base scene has one).
std::string case_scene(const toml::table& base, const StudySpec& s, std::size_t c);

} // namespace liquepipe::io
