// liquepipe — the soil of a coupled run, behind one interface: what the time
// loop (PipeSoilInteraction) asks of the re-consolidating sand, whichever
// model gives it (none, the paper's column p'(z, t), or the plane u_e on the
// flow mesh). The model is chosen once, in make_soil_model().
#pragma once

#include "common/dolfinx_fwd.h"
#include "consolidation/ConsolidationParameters.h"
#include "meshing/PipeMeshes.h"
#include "pipe/MovingPlaneConsolidation.h"
#include "pipe/StepRecord.h"
#include "rheology/EnhancedBingham.h"

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <mpi.h>

namespace liquepipe
{
class FlowSolver;
namespace io
{
class CsvTable;
class ResultsDirectory;
class StateArchive;
class Summary;
} // namespace io

/// Which model gives the soil's p' (and so tau_y, eta: Eqs. 4-7).
enum class SoilModelKind
{
  /// consolidation.enabled = false: p' = 0, the liquefied tau_y^0, eta^0
  /// throughout the run
  none,
  /// The paper's 1D re-consolidation p'(z, t) (Eqs. 10-14) by depth
  column,
  /// The 2D re-consolidation on the flow mesh, u_e carried with the sand
  plane
};

/// @brief The soil of a run: the one choice of a scene's [consolidation].
struct SoilParameters
{
  SoilModelKind model = SoilModelKind::none;
  /// The soil, its permeability, stiffness and time stepping (column and
  /// plane; unused by none)
  ConsolidationParameters consolidation;
  /// The plane model's drained boundaries and zones (plane only)
  PlaneSoilParameters plane;
};

/// Where the pipe is, for the soil's readings there (SI, the mesh's x, y).
struct PipeLocation
{
  std::array<double, 2> centre = {0, 0}; ///< [m]
  double radius = 0;                     ///< [m]
};

/// p' at the pipe [Pa]: at the last accepted step and in the trial state.
struct PipeStressChange
{
  double accepted = 0, trial = 0;
};

/// @brief Where a soil model writes its own tables: the run's results
/// folder, continuing an earlier run's tables on a restart.
struct SoilOutputs
{
  MPI_Comm comm = MPI_COMM_NULL;
  io::ResultsDirectory* results = nullptr;
  /// maps.csv (output.maps): nodal u_e, p', tau_y, eta at every output time
  bool maps = false;
  /// A restart (of the run in the results folder) from this time [s]: its
  /// tables keep their rows up to it
  std::optional<double> restart_time;

  /// @brief The staged table `name` with `columns`, and on a restart the
  /// earlier run's rows up to its time. Collective.
  std::unique_ptr<io::CsvTable> table(const std::string& name,
                                      std::vector<std::string> columns) const;
};

/// @brief What the coupled run asks of its soil. Run time t is the
/// simulation's clock (0 at the start); a model offsets it by the
/// consolidation time at the start itself.
///
/// Steps are tentative until committed: fill_rheology() advances from the
/// last committed state to any later t (a retried step advances again, to
/// a shorter t), commit() accepts the state of a step.
class SoilModel
{
public:
  virtual ~SoilModel() = default;

  /// "none", "column" or "plane" (summary.toml: consolidation_model).
  virtual std::string name() const = 0;
  /// Start-up text: the soil and how it gives the rheology.
  virtual std::string describe() const = 0;

  /// @brief Onto the flow mesh `domain`: the first one, or one regenerated
  /// around the pipe (the state carried over). Collective.
  virtual void move_to(const meshing::Domain& domain, LoopTimings& timings) = 0;
  /// @brief Advance to run time `t` (from the committed state; the sand
  /// moving with `flow`'s last solution) and fill tau_y and eta into `flow`
  /// and p' into `p_eff` (the flow's P1 space) at every node where it is
  /// now. Collective.
  /// @throws ConsolidationError if the re-consolidation's steps fail
  virtual void fill_rheology(double t, FlowSolver& flow, dolfinx::fem::Function<double>& p_eff,
                             LoopTimings& timings)
      = 0;

  /// @brief p' at the pipe at run time `t` >= `accepted` (the last accepted
  /// step's time) [Pa]: the stress scale a prescribed motion's steps are
  /// limited by. The column model reads it, the plane model extrapolates
  /// it (advancing its field to every trial time would cost a solve each).
  virtual double pipe_effective_stress(double t, double accepted, const PipeLocation& pipe,
                                       LoopTimings& timings)
      = 0;
  /// @brief After fill_rheology() to a trial time: p' at the pipe there
  /// against the last accepted step's, where pipe_effective_stress() may
  /// have missed it (an extrapolating model); nothing where it is exact.
  /// Collective.
  virtual std::optional<PipeStressChange> trial_pipe_effective_stress(const PipeLocation& pipe) const
  {
    (void)pipe;
    return std::nullopt;
  }
  /// @brief The trial step of size `dt` [s] is retried shorter: aim the
  /// next prediction with the rate of `change` over it.
  virtual void correct_prediction(const PipeStressChange& change, double dt)
  {
    (void)change, (void)dt;
  }

  /// @brief p' (p_eff_pipe) and u_e at the pipe into the record of the
  /// step of size `dt` accepted at run time `t`. Collective.
  virtual void probe(StepRecord& record, const PipeLocation& pipe, double t, double dt) = 0;
  /// @brief The step to run time `t` is accepted: its state committed, the
  /// history before it forgotten.
  virtual void commit(double t) = 0;

  /// Store the committed state (this rank's part).
  virtual void save_state(io::StateArchive& archive) const = 0;
  /// @brief Continue from a state stored by save_state() (after move_to()
  /// of the mesh it was stored on, at the same position).
  virtual void load_state(const io::StateArchive& archive) = 0;
  /// @brief Refuse a checkpoint written by a run with another soil model.
  /// @throws std::runtime_error naming both
  void check_checkpoint(const io::StateArchive& archive) const;

  /// Re-consolidation steps so far (summary.toml: consolidation_steps).
  virtual int steps() const = 0;
  /// The model's own results in summary.toml (wall time, water balance).
  virtual void summarise(io::Summary& summary, const LoopTimings& timings) const
  {
    (void)summary, (void)timings;
  }
  /// Nodal fields of its own for fields.xdmf, by name (on the flow mesh).
  virtual std::vector<std::pair<std::string, std::shared_ptr<const dolfinx::fem::Function<double>>>>
  output_fields()
  {
    return {};
  }
  /// @brief Open the model's own tables (maps.csv, drainage.csv). Collective.
  virtual void open_outputs(const SoilOutputs& outputs) { (void)outputs; }
  /// @brief Their rows at the run's current time `t` (the rheology refilled
  /// at the nodes where they are now, for maps.csv). Collective.
  virtual void write_outputs(double t, FlowSolver& flow, dolfinx::fem::Function<double>& p_eff,
                             LoopTimings& timings)
  {
    (void)t, (void)flow, (void)p_eff, (void)timings;
  }
  /// Close the tables (before the results are committed).
  virtual void close_outputs() {}
};

/// @brief The soil model `soil` asks for, in the run's tank (its surface at
/// tank.height) with the base soil's `rheology`, at consolidation time
/// `start_time` [s] at run time 0. The only place the model is chosen.
/// @throws ConsolidationError if the re-consolidation up to `start_time`
/// fails; std::invalid_argument on bad parameters
std::unique_ptr<SoilModel> make_soil_model(const SoilParameters& soil,
                                           const meshing::TankGeometry& tank,
                                           const EnhancedBinghamParameters& rheology,
                                           double start_time);

} // namespace liquepipe
