// liquepipe — a calibration file (`liquepipe calibrate`): the base scene,
// the parameters to fit with their bounds, fixed changes to the scene, and
// the measured curve, all read and checked before the first run.
#pragma once

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace liquepipe::io
{

/// One parameter to fit: a dotted scene key with a start and bounds.
struct CalibrationParameter
{
  std::string key;
  double start = 0, lower = 0, upper = 0;
  /// The parameter's typical magnitude (0: not given): the scale of "a 10 %
  /// change" where the fitted value is smaller (FitData::typical); needed
  /// where start = 0
  double typical = 0;
  double scale = 1; ///< p = scale · x: the fit works on x ~ 1 (|start|, or typical)
  std::string short_name() const { return key.substr(key.rfind('.') + 1); }
};

/// Everything a calibration file says, checked.
struct CalibrationSpec
{
  std::filesystem::path file;
  std::string name;
  std::filesystem::path scene;
  std::vector<CalibrationParameter> parameters;
  toml::table file_table; ///< the calibration file (owns the [set] values)
  // [data]
  std::filesystem::path data_file;
  std::string time_column = "t", value_column, weight_column, quantity;
  double scale = 1;         ///< data value · scale = the quantity in SI
  double sigma = 0;         ///< measurement standard deviation (0: estimate)
  double resolution = 1e-3; ///< relative to the data's range
  double window[2] = {-std::numeric_limits<double>::infinity(),
                      std::numeric_limits<double>::infinity()};
  // [calibration]
  int max_runs = 60;
  /// relative finite-difference step: 1e-2, not 1e-3: the runs carry numerical noise
  /// (adaptive steps, Newton tolerances) that 1e-3 turned into a Jacobian too wrong in
  /// the poorly determined direction (pipe 3 from 20 s: 95 % CIs that missed the truth)
  double difference_step = 1e-2;
  double tolerance = 1e-3;  ///< relative parameter step at convergence
  double confidence = 0.95;
  double damping = 1e-2;    ///< initial Marquardt λ
  // the data, SI, inside the window; weights normalised to mean 1
  std::vector<double> t, d, w;
};

/// @brief Read and check a calibration file (the scene itself is checked by
/// the caller, which knows the command). Every refusal names the file, the
/// key, the value and what is allowed.
CalibrationSpec read_calibration(const std::filesystem::path& file);

/// @brief The base scene with the [set] changes of the calibration file.
toml::table calibration_base_scene(const CalibrationSpec& spec);

/// @brief The scene with parameters p. For the calibration's runs
/// (`for_runs`) without fields or checkpoints: only pipe.csv is compared.
std::string calibration_scene_text(const toml::table& base, const CalibrationSpec& spec,
                                   const std::vector<double>& p, bool for_runs);

} // namespace liquepipe::io
