// liquepipe — scenes derived from a base scene by setting dotted keys, and
// running them over groups of MPI ranks: shared by `study` and `calibrate`.
#pragma once

#include "commands.h"

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <mpi.h>
#include <toml++/toml.h>

namespace liquepipe::app::cases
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

/// @brief Reject a scene the command would refuse (unknown keys with a
/// did-you-mean, out-of-range values), without running it. `drag` scenes are
/// read inside the command: nothing is checked for them here.
/// @param[in] command "run", "drag" or "consolidate"
/// @param[in] text the scene (TOML)
/// @param[in] name the file name used in error messages
void check_scene(const std::string& command, const std::string& text,
                 const std::string& name);

/// @brief The numbers of a flat TOML file (summary.toml), in file order;
/// empty if the file is missing or unreadable.
std::vector<std::pair<std::string, double>> summary_numbers(const std::filesystem::path& file);

/// What one case run gave.
struct CaseResult
{
  int code = 0;        ///< the command's exit code (1 for an exception)
  double wall = 0;     ///< [s]
  std::string error;   ///< the exception's message, if any
};

/// @brief Run one case scene as `liquepipe COMMAND input --out case_dir`
/// would, quietly (its log kept to warnings, no plots, no --verify,
/// no restart). Collective on `group`; rank 0 of `group` writes `input`.
CaseResult run_case(MPI_Comm group, const std::string& command, const std::string& text,
                    const std::filesystem::path& input, const std::filesystem::path& case_dir,
                    const CommonOptions& options);

/// Groups of ranks for independent cases (an MPI_Comm_split of `comm`).
struct Groups
{
  /// @throws std::runtime_error if group_size does not divide the ranks
  Groups(MPI_Comm comm, int group_size);
  ~Groups();
  Groups(const Groups&) = delete;
  Groups& operator=(const Groups&) = delete;
  MPI_Comm comm = MPI_COMM_NULL; ///< this rank's group
  int count = 1;                 ///< number of groups
  int index = 0;                 ///< this rank's group
  int size = 1;                  ///< ranks per group
  bool leader = true;            ///< rank 0 of its group
};

} // namespace liquepipe::app::cases
