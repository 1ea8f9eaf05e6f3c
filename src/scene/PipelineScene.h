// liquepipe — reading a pipeline file (`liquepipe pipeline`): the beam, its
// supports and stations, the time stepping, and one `run` scene per section
// (a base scene, keys set in all sections by [sections.set], per-section
// values by [sections.vary]), every part checked before
// anything runs.
#pragma once

#include "beam/Beam.h"
#include "pipeline/Pipeline.h"
#include "scene/RunScene.h"

#include <filesystem>
#include <string>
#include <vector>

namespace liquepipe::io
{

/// What `pipeline` writes besides pipeline.csv and summary.toml.
struct PipelineOutput
{
  /// profile.csv and beam.xdmf (w, M, epsilon along the beam) and the
  /// sections' fields.xdmf every this many seconds [s]
  double interval = 1.0;
  bool xdmf = true;            ///< the sections' fields and the beam's XDMF
  std::vector<double> plot_stations; ///< w(t) curves at these s [m] (default: all stations)
  std::vector<double> plot_times;    ///< profiles w(s), M(s), epsilon(s) at these t [s] (default: 5 output times)
  /// A bending-strain limit to draw and compare with (0: none), and where it comes from.
  double strain_limit = 0;
  std::string strain_limit_source;
};

/// Everything a pipeline is built from.
struct PipelineSpec
{
  std::string name;
  std::filesystem::path file;          ///< the pipeline file
  std::filesystem::path section_scene; ///< the base run scene of the sections
  beam::BeamParameters beam;
  std::vector<double> stations;        ///< s_i [m]
  pipeline::PipelineParameters parameters;
  std::vector<RunSpec> sections;       ///< per station, its run scene read
  std::vector<std::string> section_texts; ///< per station, its resolved scene (TOML)
  std::vector<std::string> varied;     ///< the keys of [sections.vary]
  PipelineOutput output;
  std::string resolved;                ///< the resolved pipeline file (TOML)
};

/// @brief Read and check a pipeline file and every section's scene. Every
/// refusal is a SceneError naming the file, the key, the value and what is
/// allowed; a section's own refusal also names the section and its station.
PipelineSpec read_pipeline(const std::filesystem::path& file);

} // namespace liquepipe::io
