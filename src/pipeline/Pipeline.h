// liquepipe — a flexible pipeline (issue 23): 2D soil sections at stations
// along an Euler–Bernoulli beam, coupled implicitly in every time step, the
// sections spread over groups of MPI ranks. SI units.
#pragma once

#include "beam/Beam.h"
#include "calibration/ModelRuns.h"
#include "pipe/PipeSoilInteraction.h"

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <mpi.h>

namespace liquepipe::pipeline
{

/// @brief Time stepping and interface coupling of a pipeline, SI units.
struct PipelineParameters
{
  double end_time = 30;        ///< [s]
  double initial_step = 1e-3;  ///< [s]
  double min_step = 1e-6;      ///< [s]; below it the run gives up
  double max_step = 2.0;       ///< [s]
  double fixed_step = 0;       ///< > 0: constant steps, no error control [s]
  /// Local time-discretisation error allowed per step on the largest
  /// station displacement [m] (as interaction.displacement_tolerance).
  double displacement_tolerance = 2e-5;
  double max_step_growth = 2.0;
  int max_step_failures = 10;
  /// The coupling iterations stop when the station-velocity update is below
  /// this fraction of the largest station velocity. Not much below 1e-6: the
  /// sections' forces carry the round-off of their Newton solves, at which
  /// the updates stall.
  double coupling_tolerance = 1e-6;
  int coupling_max_iterations = 30;
  /// The velocity scale of the tolerance is at least this [m/s]: the
  /// sections' arrest speed (a pipe slower than it counts as arrested), so
  /// that an arresting pipe does not chase round-off velocities.
  double velocity_floor = 1e-6;
  /// Where the flow method gives no tangent, the first step's dF/dv is a
  /// finite difference over max(this, 1 % of |v|) [m/s] (later steps:
  /// secants of the iterations).
  double tangent_probe = 1e-5;

  /// @brief Throws std::invalid_argument naming the field.
  void validate() const;
  std::string describe() const;
};

/// @brief Builds section i's coupled problem on the communicator of the
/// group that owns it (collective on that communicator).
using SectionFactory
    = std::function<std::unique_ptr<PipeSoilInteraction>(std::size_t i, MPI_Comm group)>;

/// What one accepted pipeline step did.
struct PipelineStep
{
  int step = 0;
  double t = 0, dt = 0;
  int coupling_iterations = 0;  ///< accepted attempt
  double coupling_residual = 0; ///< its last velocity update / velocity scale
  int rejected = 0;             ///< attempts rejected before this one
  double error_estimate = 0;    ///< [m], largest over the stations
  long newton_iterations = 0;   ///< flow iterations of all sections, all attempts
  double wall_time = 0;         ///< [s]
  double section_time = 0;      ///< [s] of it in this group's section solves
  double exchange_time = 0;     ///< [s] of it gathering forces (MPI, incl. waiting)
  std::vector<double> w, v, F;  ///< per station [m, m/s, N/m] (F: fluid force, buoyancy included)
  int arrested = 0;             ///< sections whose pipe is arrested (StepRecord::arrested)
};

/// @brief The failure of a pipeline step (every rank throws it).
class PipelineFailure : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

/// @brief N soil sections (PipeSoilInteraction, driven) at the stations of
/// a beam. Per step: the beam predicts the station displacements, each
/// section moves its mesh there and fills its rheology at t + dt; then the
/// beam's implicit step iterates on the station velocities, each iteration
/// solving every section's flow at its station's velocity and gathering the
/// forces F_i and tangents dF_i/dv_i on every rank, where the small beam
/// problem is solved redundantly. Tangents: the flow method's own
/// (regularised Newton: the response to a unit pipe velocity through its
/// factorised Jacobian, one back-substitution, so the coupling is Newton's
/// method); for a method without one (the exact-yield methods), a finite
/// difference in the first step, then the secant of the last two iterations
/// of each station (the interface Jacobian is diagonal in the sections, so
/// this is a per-station secant method: superlinear), the last step's
/// secant to start a step.
/// The step size follows the largest station's displacement error, as
/// PipeSoilInteraction's does.
///
/// Section i runs on rank group i mod groups (calibration::RankGroups): the
/// gathered numbers are sums of one contribution each, so any number of
/// groups gives the same beam problem to the last bit for the same section
/// results.
class Pipeline
{
public:
  /// @param[in] groups the rank groups (outlives the pipeline)
  /// @param[in] weight W_i, the weight per length of the pipe at each
  /// station (its contents included) [N/m], along w (negative: down)
  Pipeline(const calibration::RankGroups& groups, const beam::BeamParameters& beam,
           std::vector<double> stations, std::vector<double> weight,
           const PipelineParameters& parameters, const SectionFactory& factory);

  /// @brief One accepted step. Collective on the world communicator.
  /// @throws PipelineFailure with the reason (on every rank)
  PipelineStep step();
  bool finished() const { return _t >= _p.end_time * (1 - 1e-12); }
  /// @brief Go on to a later end time [s] (a step lands on it exactly).
  void set_end_time(double t)
  {
    if (!(t >= _t))
      throw std::invalid_argument("pipeline: the end time must not be before the present");
    _p.end_time = t;
  }
  double time() const { return _t; }
  int steps() const { return _step; }
  const beam::Beam& beam() const { return _beam; }
  std::size_t num_sections() const { return _stations.size(); }
  /// True if this rank's group owns section i.
  bool owns(std::size_t i) const { return _groups.owner(i) == _groups.index; }
  /// Section i (owned by this rank's group), else null.
  PipeSoilInteraction* section(std::size_t i) { return _sections.at(i).get(); }
  /// The sections' last accepted records (owned ones; others default).
  const std::vector<StepRecord>& records() const { return _records; }
  const calibration::RankGroups& groups() const { return _groups; }
  /// Total coupling iterations (accepted and rejected attempts).
  long total_coupling_iterations() const { return _total_coupling; }

private:
  /// F_i and dF_i/dv_i of every station for the station velocities v
  /// (collective); `failed` counts sections whose solve failed.
  beam::StationResponse respond(const std::vector<double>& v, int& failed, double& section_time,
                                double& exchange_time, long& newton);

  const calibration::RankGroups& _groups;
  PipelineParameters _p;
  std::vector<double> _stations, _weight;
  beam::Beam _beam;
  std::vector<std::unique_ptr<PipeSoilInteraction>> _sections; ///< owned ones, else null
  std::vector<StepRecord> _records;
  /// Per station: the tangent to start the next step with, and within a
  /// step the last iterate (v, F) for the secant.
  std::vector<double> _tangent, _last_v, _last_F;
  bool _have_tangent = false, _have_last = false;
  double _t = 0, _dt;
  int _step = 0;
  long _total_coupling = 0;
  /// This rank's first failed section of the step (-1: none) and why.
  int _failure_section = -1;
  std::string _failure;
};

/// @brief The rigid-body stiffness of the beam's supports per unit length
/// for a vertical translation [N/m^2]: sum of the translational springs /
/// L, infinite if a support is clamped or pinned (the consistency check's
/// single-section spring). Supports only: foundations are not counted.
double rigid_translation_stiffness(const beam::BeamParameters& beam);

} // namespace liquepipe::pipeline
