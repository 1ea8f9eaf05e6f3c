// liquepipe consolidate, plane model: the 2D re-consolidation of the soil
// around a pipe held in place (consolidation.model = "plane"). read
// (scene/PlaneConsolidationScene) → mesh (gmsh) → step to each output time
// (probes.csv at the pipe's crown, invert and springline against the column
// model, dissipation.csv with the water through each boundary, maps.csv,
// fields.xdmf) → summary.toml → plots.
#include "app/commands.h"
#include "app/consolidate_plane.h"
#include "common/Clock.h"

#include "consolidation/PlaneConsolidation.h"
#include "consolidation/Reconsolidation1D.h"
#include "format/CsvTable.h"
#include "format/NodalMap.h"
#include "format/Results.h"
#include "format/Summary.h"
#include "format/XdmfTimeSeries.h"
#include "meshing/ColumnStrip.h"
#include "meshing/PipeMeshes.h"
#include "rheology/EnhancedBingham.h"
#include "scene/PlaneConsolidationScene.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <functional>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/fem/DirichletBC.h>
#include <dolfinx/fem/utils.h>
#include <dolfinx/io/XDMFFile.h>
#include <dolfinx/la/Vector.h>
#include <dolfinx/mesh/Mesh.h>
#include <dolfinx/mesh/MeshTags.h>
#include <fmt/format.h>

namespace liquepipe::app
{
namespace
{
namespace fs = std::filesystem;
using meshing::BoundaryTag;

/// A node of the pipe boundary where u_e is reported (crown, invert,
/// springline): its owner rank and local dof there.
struct Probe
{
  std::string name;
  double depth = 0; ///< below the surface [m]
  int owner = 0;
  std::int32_t dof = -1;
};

class PlaneConsolidateCommand : SceneCommand
{
public:
  PlaneConsolidateCommand(MPI_Comm comm, const CommonOptions& options, io::Scene scene,
                          const std::string& name, io::PlaneConsolidationSpec spec);
  void open_results();
  void loop();
  int finish();

private:
  io::PlaneConsolidationSpec _spec;
  meshing::Domain _domain;
  std::unique_ptr<PlaneConsolidation> _plane;
  std::unique_ptr<Reconsolidation1D> _column; ///< the paper's model, alongside
  /// tau_y and eta from the local p' (Eqs. 4-7), when [rheology] is given
  std::shared_ptr<dolfinx::fem::Function<double>> _yield_stress, _viscosity;
  std::vector<Probe> _probes;
  std::unique_ptr<io::ResultsDirectory> _results;
  std::unique_ptr<io::CsvTable> _probe_table, _balance, _maps;
  std::unique_ptr<dolfinx::io::XDMFFile> _xdmf;
  int _steps = 0, _newton = 0, _rejected = 0, _interrupted = 0;
  bool _reconsolidated = false; ///< the state is final (stopped before time.end_time)
  std::string _failure;
  Clock::time_point _start = Clock::now();

  void locate_probes();
  double probe_value(const Probe& p, const dolfinx::fem::Function<double>& f) const;
  void write_output(double t);
  void write_balance(double dt, int newton, bool column_failed = false);
  /// One accepted step of the plane model towards `t_out` and the column
  /// model to the same time (dissipation.csv's row).
  void step_to(double t_out, int& steps, int& newton, double& last_dt);
};

PlaneConsolidateCommand::PlaneConsolidateCommand(MPI_Comm comm, const CommonOptions& options,
                                                 io::Scene scene, const std::string& name,
                                                 io::PlaneConsolidationSpec spec)
    : SceneCommand(comm, options, std::move(scene)), _spec(std::move(spec))
{
  _name = name;
  _dir = options.out_dir ? *options.out_dir : fs::path("results") / _name;
  auto log = logger();
  log->info("liquepipe consolidate (plane): scene '{}' from {}", _name,
            options.scene_file.string());
  log->info("{}", _spec.soil.describe());
  std::string drainage;
  for (auto& [boundary, kind] : _spec.drainage)
    drainage += fmt::format("{}{} {}", drainage.empty() ? "" : ", ", boundary, kind);
  log->info("drainage: {}", drainage);
  _column = std::make_unique<Reconsolidation1D>(MPI_COMM_SELF, _spec.soil);
  // A laterally uniform layer: the column's rows in one column of
  // quadrilaterals (the plane equations are then the column's exactly).
  _domain = _spec.strip
                ? meshing::build_column_strip(comm, _spec.tank.width, _column->node_depths())
                : meshing::build_tank(comm, _spec.tank);
  _plane = std::make_unique<PlaneConsolidation>(_domain.mesh, *_domain.facet_tags, _spec.soil,
                                                _spec.tank.height, _spec.drained);
  if (_spec.strip)
    log->info("2D mesh: {} Q1 nodes, a laterally uniform layer {} m wide, {} rows; output to {}",
              _plane->num_dofs(), _spec.tank.width, _column->node_depths().size() - 1,
              _dir.string());
  else
    log->info("2D mesh: {} P1 nodes ({} x {} m, pipe D = {} m at y = {} m); output to {}",
              _plane->num_dofs(), _spec.tank.width, _spec.tank.height, _spec.tank.pipe_diameter,
              _spec.tank.pipe_y, _dir.string());
  locate_probes();
  if (_spec.rheology)
  {
    auto V = _plane->excess_pore_pressure_function()->function_space();
    _yield_stress = std::make_shared<dolfinx::fem::Function<double>>(V);
    _yield_stress->name = "tau_y";
    _viscosity = std::make_shared<dolfinx::fem::Function<double>>(V);
    _viscosity->name = "eta";
    log->info("{}", _spec.rheology->describe());
  }
}

void PlaneConsolidateCommand::locate_probes()
{
  auto V = _plane->excess_pore_pressure_function()->function_space();
  const std::vector<double> X = V->tabulate_dof_coordinates(false);
  const std::int32_t n_owned = V->dofmap()->index_map->size_local();
  int rank;
  MPI_Comm_rank(_comm, &rank);
  // Candidate nodes and a score per probe (the best node wins): around a
  // pipe its boundary nodes, highest (crown), lowest (invert), furthest
  // along +x (springline); in a uniform layer the left edge's nodes closest
  // to each output depth.
  std::vector<std::int32_t> candidates;
  std::vector<std::function<double(std::int32_t)>> scores;
  const double H = _spec.tank.height;
  if (_spec.strip)
  {
    for (std::int32_t d = 0; d < n_owned; ++d)
      if (std::abs(X[3 * d]) < 1e-12 * H)
        candidates.push_back(d);
    std::vector<double> depths = _spec.output.depths;
    if (depths.empty())
      depths = {0.25 * H, 0.5 * H, 0.75 * H};
    for (double z : depths)
    {
      _probes.push_back({fmt::format("z={:g}", z)});
      scores.push_back([&X, z, H](std::int32_t d) { return -std::abs(H - X[3 * d + 1] - z); });
    }
  }
  else
  {
    const auto& tags = *_domain.facet_tags;
    std::vector<std::int32_t> facets;
    for (std::size_t i = 0; i < tags.values().size(); ++i)
      if (tags.values()[i] == BoundaryTag::pipe)
        facets.push_back(tags.indices()[i]);
    for (auto d : dolfinx::fem::locate_dofs_topological(*V, 1, facets))
      if (d < n_owned)
        candidates.push_back(d);
    _probes = {{"crown"}, {"invert"}, {"springline"}};
    scores = {[&X](std::int32_t d) { return X[3 * d + 1]; },
              [&X](std::int32_t d) { return -X[3 * d + 1]; },
              [&X](std::int32_t d) { return X[3 * d]; }};
  }
  for (std::size_t k = 0; k < _probes.size(); ++k)
  {
    struct
    {
      double value;
      int rank;
    } mine{-1e300, rank}, best;
    for (auto d : candidates)
      if (scores[k](d) > mine.value)
        mine.value = scores[k](d), _probes[k].dof = d;
    MPI_Allreduce(&mine, &best, 1, MPI_DOUBLE_INT, MPI_MAXLOC, _comm);
    _probes[k].owner = best.rank;
    double y = rank == best.rank ? X[3 * _probes[k].dof + 1] : 0;
    MPI_Bcast(&y, 1, MPI_DOUBLE, best.rank, _comm);
    _probes[k].depth = H - y;
  }
}

double PlaneConsolidateCommand::probe_value(const Probe& p,
                                            const dolfinx::fem::Function<double>& f) const
{
  int rank;
  MPI_Comm_rank(_comm, &rank);
  double v = rank == p.owner ? f.x()->array()[p.dof] : 0;
  MPI_Bcast(&v, 1, MPI_DOUBLE, p.owner, _comm);
  return v;
}

void PlaneConsolidateCommand::open_results()
{
  _results = std::make_unique<io::ResultsDirectory>(_comm, _dir);
  io::write_text(_comm, _results->staged("scene.toml"), _scene.resolved_text());
  std::vector<std::string> columns = {"t"};
  for (auto& p : _probes)
    for (const char* q : {"u_e_", "p_eff_", "u_e_column_", "p_eff_column_"})
      columns.push_back(q + p.name);
  _probe_table = std::make_unique<io::CsvTable>(_comm, _results->staged("probes.csv"), columns);
  columns = {"t", "dt", "newton_iterations", "degree_of_dissipation",
             "degree_of_dissipation_column", "max_u_e", "volume_change"};
  if (!_spec.strip)
    columns.push_back("pipe_flux");
  for (auto& [boundary, kind] : _spec.drainage)
    if (kind == "drained")
      columns.push_back("expelled_" + boundary);
  _balance = std::make_unique<io::CsvTable>(_comm, _results->staged("dissipation.csv"), columns);
  if (_spec.maps)
  {
    std::vector<std::string> map_columns = {"t", "x", "y", "u_e", "p_eff"};
    if (_spec.rheology)
      map_columns.insert(map_columns.end(), {"tau_y", "eta"});
    _maps = std::make_unique<io::CsvTable>(_comm, _results->staged("maps.csv"), map_columns);
  }
  if (_spec.output.xdmf)
  {
    _xdmf = std::make_unique<dolfinx::io::XDMFFile>(_comm, _results->staged("fields.xdmf"), "w");
    _xdmf->write_mesh(*_domain.mesh);
  }
  write_output(0.0);
  write_balance(0.0, 0);
}

void PlaneConsolidateCommand::write_output(double t)
{
  auto fields = _plane->output_fields(); // u_e, sigma_v_eff, e, k, E_oed, p_eff
  if (_spec.rheology)
  {
    // Eqs. (4)-(7) at every node from the local p' (no communication: the
    // fields share the space, ghosts included).
    const EnhancedBingham law(*_spec.rheology);
    std::span<const double> p_eff = fields[5]->x()->array();
    std::span<double> tau = _yield_stress->x()->mutable_array(),
                      eta = _viscosity->x()->mutable_array();
    for (std::size_t i = 0; i < p_eff.size(); ++i)
      tau[i] = law.yield_stress(p_eff[i]), eta[i] = law.viscosity(p_eff[i]);
    fields.push_back(_yield_stress);
    fields.push_back(_viscosity);
  }
  auto row = _probe_table->row().set("t", t);
  for (auto& p : _probes)
  {
    row.set("u_e_" + p.name, probe_value(p, *fields[0]));
    row.set("p_eff_" + p.name, probe_value(p, *fields[5]));
    // The column's p' by the plane model's definition, max(gamma' d - u_e, 0)
    // (= Eq. 10's -Delta u_e when r_u,0 = 1), so that the two compare.
    const double u_column = _column->excess_pore_pressure(p.depth);
    row.set("u_e_column_" + p.name, u_column);
    row.set("p_eff_column_" + p.name,
            std::max(_spec.soil.buoyant_unit_weight() * p.depth - u_column, 0.0));
  }
  _probe_table->write(row);
  if (_maps)
  {
    std::vector<std::shared_ptr<const dolfinx::fem::Function<double>>> map = {fields[0], fields[5]};
    std::vector<std::string> names = {"u_e", "p_eff"};
    if (_spec.rheology)
    {
      map.insert(map.end(), {fields[6], fields[7]});
      names.insert(names.end(), {"tau_y", "eta"});
    }
    io::write_nodal_map(_comm, *_maps, t, map, names);
  }
  if (_xdmf)
    for (auto& f : fields)
      _xdmf->write_function(*f, t);
}

void PlaneConsolidateCommand::write_balance(double dt, int newton, bool column_failed)
{
  auto row = _balance->row().set("t", _plane->time()).set("dt", dt)
                 .set("newton_iterations", newton)
                 .set("degree_of_dissipation", _plane->degree_of_dissipation())
                 .set("degree_of_dissipation_column",
                      column_failed ? std::numeric_limits<double>::quiet_NaN()
                                    : _column->degree_of_dissipation())
                 .set("max_u_e", _plane->max_excess_pore_pressure())
                 .set("volume_change", _plane->volume_change());
  if (!_spec.strip)
    row.set("pipe_flux", _plane->boundary_flux(BoundaryTag::pipe));
  const std::pair<const char*, int> tags[] = {{"surface", BoundaryTag::free_surface},
                                              {"base", BoundaryTag::bottom},
                                              {"walls", BoundaryTag::side_wall},
                                              {"pipe", BoundaryTag::pipe}};
  for (auto [boundary, tag] : tags)
    if (std::find(_spec.drained.begin(), _spec.drained.end(), tag) != _spec.drained.end())
      row.set("expelled_" + std::string(boundary), _plane->expelled_water(tag));
  _balance->write(row);
}

void PlaneConsolidateCommand::step_to(double t_out, int& steps, int& newton, double& last_dt)
{
  if (_steps >= io::ConsolidationOutput::max_steps)
    throw ConsolidationError(fmt::format("{} steps: stopping (the limit of a run); lower "
                                         "time.end_time",
                                         _steps));
  AdvanceStats s;
  try
  {
    s = _plane->advance_one_step(t_out);
  }
  catch (const ConsolidationError& e)
  {
    throw ConsolidationError(std::string("the plane model: ") + e.what());
  }
  steps += s.steps;
  newton += s.newton_iterations;
  _steps += s.steps; // (counted at once: a failure later keeps them)
  _newton += s.newton_iterations;
  _rejected += s.rejected;
  last_dt = s.last_step;
  // The companion column model (degree_of_dissipation_column): a failure of
  // its own still leaves the plane model's step in the tables.
  try
  {
    _column->advance_or_hold(_plane->time(), "the column model's time");
  }
  catch (const ConsolidationError& e)
  {
    write_balance(s.last_step, s.newton_iterations, true);
    throw ConsolidationError(
        std::string("the column model beside it (degree_of_dissipation_column; the plane "
                    "model's steps up to t = ")
        + fmt::format("{:.6g}", _plane->time()) + " s are in the tables): " + e.what());
  }
  write_balance(s.last_step, s.newton_iterations);
  _reconsolidated = _plane->fully_reconsolidated();
  io::work_unit_done(); // --stop-after-steps
  _interrupted = io::stop_requested(_comm);
}

/// To each output time in turn, until the end time, full re-consolidation
/// (the state is final, as the column model stops) or SIGINT/SIGTERM
/// (after the step in progress).
void PlaneConsolidateCommand::loop()
{
  const auto t_loop = Clock::now();
  double t_prev = 0;
  const double end = _spec.output.end_time;
  try
  {
    while (_plane->time() < end and !_interrupted and !_reconsolidated)
    {
      const double t_out = _spec.output.next_time(t_prev);
      int steps = 0, newton = 0;
      double last_dt = 0;
      while (_plane->time() < t_out and !_interrupted and !_reconsolidated)
        step_to(t_out, steps, newton, last_dt);
      t_prev = _plane->time();
      write_output(t_prev);
      const double elapsed = seconds_since(t_loop);
      // Done: by time, or by the dissipation when that is further.
      const double done = std::max(t_prev / end, _plane->degree_of_dissipation());
      logger()->info("t = {:9.3f} s  dt = {:8.3g} s  steps {:4d}  Newton {:4d}  max u_e = {:9.2f} "
                     "Pa  U = {:6.2f} % (column {:6.2f} %)  ETA {}",
                     t_prev, last_dt, steps, newton, _plane->max_excess_pore_pressure(),
                     100 * _plane->degree_of_dissipation(),
                     100 * _column->degree_of_dissipation(),
                     done >= 1 or _reconsolidated
                         ? std::string("0 s")
                         : fmt::format("{:.0f} s", elapsed / std::max(done, 1e-9) * (1 - done)));
    }
  }
  catch (const ConsolidationError& e)
  {
    _failure = e.what(); // the steps done are kept (committed, status "failed")
  }
}

int PlaneConsolidateCommand::finish()
{
  auto log = logger();
  if (_reconsolidated and _plane->time() < _spec.output.end_time)
    log->info("fully re-consolidated at t = {:.6g} s (U = {:.6f} %, max |u_e| <= {:g} of the "
              "initial maximum): the state is final, stopping before time.end_time = {:g} s",
              _plane->time(), 100 * _plane->degree_of_dissipation(),
              ConsolidationSolver::reconsolidated_tolerance, _spec.output.end_time);
  if (_xdmf)
  {
    _xdmf->close();
    io::merge_xdmf_time_series(_comm, _results->staged("fields.xdmf"));
  }
  const double expelled = _plane->expelled_water(), change = _plane->volume_change();
  const double balance = std::abs(expelled - change) / std::max(std::abs(change), 1e-300);
  const auto& tm = _plane->timings();
  const double total = seconds_since(_start);
  log->info("done: {} steps ({} rejected), {} Newton iterations; total {:.2f} s: assembly "
            "{:.2f} s, linear solves {:.2f} s, the rest (steps, outputs, column model) {:.2f} s",
            _steps, _rejected, _newton, total, tm.assembly, tm.linear_solve,
            total - tm.assembly - tm.linear_solve);
  log->info("final: U = {:.3f} % (column model {:.3f} %), water expelled {:.6g} m^2/m, volume "
            "change {:.6g} m^2/m (balance {:.1e})",
            100 * _plane->degree_of_dissipation(), 100 * _column->degree_of_dissipation(),
            expelled, change, balance);
  io::Summary sum;
  sum.set("status", !_failure.empty() ? "failed" : _interrupted ? "interrupted" : "completed");
  if (!_failure.empty())
    sum.set("failure", _failure);
  sum.set("model", "plane").set("end_time", _plane->time()).set("requested_end_time",
                                                                 _spec.output.end_time);
  sum.set("degree_of_dissipation", _plane->degree_of_dissipation())
      .set("degree_of_dissipation_column", _column->degree_of_dissipation())
      .set("expelled_water", expelled).set("volume_change", change)
      .set("water_balance_error", balance).set("steps", _steps)
      .set("fully_reconsolidated", _reconsolidated)
      .set("newton_iterations", _newton).set("wall_time", total)
      .set("assembly_time", tm.assembly).set("linear_solve_time", tm.linear_solve);
  sum.write(_comm, _results->staged("summary.toml"),
            {"liquepipe consolidate summary, plane model (SI units)"});
  _probe_table.reset();
  _balance.reset();
  _maps.reset();
  _results->commit();
  if (!_failure.empty())
  {
    log->error("consolidation stopped at t = {:.6g} s (the last step in dissipation.csv): {}",
               _plane->time(), _failure);
    return 2;
  }
  if (_interrupted)
  {
    log->warn("interrupted by {} at t = {:.6g} s: the {} step(s) done are in {}",
              io::signal_name(_interrupted), _plane->time(), _steps, _dir.string());
    return 128 + _interrupted;
  }
  if (_spec.output.plots and _options.plots
      and io::run_plot(_comm, "plane_consolidation", _dir, _options.quiet()))
    log->info("plots written to {}", _dir.string());
  log->info("results in {}", _dir.string());
  return 0;
}
} // namespace

int consolidate_plane(MPI_Comm comm, const CommonOptions& options, io::Scene scene,
                      const std::string& name, io::PlaneConsolidationSpec spec)
{
  PlaneConsolidateCommand command(comm, options, std::move(scene), name, std::move(spec));
  return open_loop_finish(command);
}

} // namespace liquepipe::app
