#include "pipe/PlaneSoil.h"

#include "common/Clock.h"
#include "common/Log.h"
#include "flow/FlowSolver.h"
#include "format/CsvTable.h"
#include "format/NodalMap.h"
#include "format/StateArchive.h"
#include "format/Summary.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <stdexcept>

#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>

namespace liquepipe
{

namespace
{
/// The scene's name of a boundary (meshing::BoundaryTag; [drainage] keys).
std::string boundary_name(int tag)
{
  const char* names[] = {"", "base", "walls", "surface", "pipe", "symmetry", "outer_wall"};
  return tag >= 1 and tag <= 6 ? names[tag] : "boundary_" + std::to_string(tag);
}

/// (volume change - water expelled) / volume change of a plane
/// re-consolidation [-] (0 while nothing has changed): conserved by the
/// model (issue 36) to the Newton tolerance.
double water_balance_error(const PlaneConsolidation& c)
{
  const double change = c.volume_change(), expelled = c.expelled_water();
  const double scale = std::max(std::abs(change), std::abs(expelled));
  return scale > 1e-15 ? (change - expelled) / scale : 0.0;
}
} // namespace

PlaneSoil::PlaneSoil(const ConsolidationParameters& soil, const PlaneSoilParameters& plane,
                     const EnhancedBinghamParameters& rheology, double surface_elevation,
                     bool half, double start_time)
    : _soil(soil), _plane(plane), _rheology(rheology), _surface_elevation(surface_elevation),
      _half(half), _start_time(start_time)
{
  // With zones, each node takes its zone's law (0: the base soil's).
  if (!plane.zones.empty())
  {
    std::vector<EnhancedBinghamParameters> laws = {rheology};
    laws.insert(laws.end(), plane.zone_rheology.begin(), plane.zone_rheology.end());
    for (const auto& r : laws)
    {
      r.validate();
      _zone_rheology.emplace_back(r);
    }
  }
}

PlaneSoil::~PlaneSoil() = default;

MovingPlaneConsolidation& PlaneSoil::consolidation()
{
  if (!_model)
    throw std::logic_error("PlaneSoil: not on a mesh yet (move_to)");
  return *_model;
}

const MovingPlaneConsolidation& PlaneSoil::consolidation() const
{
  if (!_model)
    throw std::logic_error("PlaneSoil: not on a mesh yet (move_to)");
  return *_model;
}

std::string PlaneSoil::describe() const
{
  std::string drained;
  for (int tag : _plane.drained_tags)
    drained += std::string(drained.empty() ? "" : ", ") + boundary_name(tag);
  return _soil.describe()
         + "\nRe-consolidation model: plane (2D, Eqs. 11-14 on the flow mesh, u_e carried with "
           "the sand; tau_y, eta from the local p'); drained: "
         + drained + "; every other boundary impervious";
}

void PlaneSoil::move_to(const meshing::Domain& domain, LoopTimings& timings)
{
  if (!_model)
  {
    _model = std::make_unique<MovingPlaneConsolidation>(domain, _soil, _surface_elevation,
                                                        _plane, _start_time);
    return;
  }
  const auto t0 = Clock::now();
  _model->move_to_mesh(domain);
  timings.transport += seconds_since(t0);
}

void PlaneSoil::fill_rheology(double t, FlowSolver& flow, dolfinx::fem::Function<double>& p_eff,
                              LoopTimings& timings)
{
  // u_e carried with the sand (the last accepted flow) and dissipated to
  // t; then tau_y, eta from the local p' at every node (Eqs. 4-7).
  const auto before = _model->timings();
  std::shared_ptr<const dolfinx::fem::Function<double>> v;
  if (flow.has_solution())
    v = flow.velocity_field();
  _model->advance_to(_start_time + t, v.get());
  const auto& after = _model->timings();
  timings.consolidation += after.diffusion - before.diffusion;
  timings.transport += after.transport - before.transport;
  const auto t0 = Clock::now();
  dolfinx::fem::Function<double> p(_model->solver().space());
  const std::vector<double> p_nodes = _model->effective_stress();
  std::copy(p_nodes.begin(), p_nodes.end(), p.x()->mutable_array().begin());
  p_eff.interpolate(p);
  if (auto zone = _model->solver().node_zone(); zone and !_zone_rheology.empty())
  {
    // Each node's zone's law (a node on an outline takes the polygon's).
    dolfinx::fem::Function<double> z(p_eff.function_space());
    z.interpolate(*zone);
    std::span<const double> pe = p_eff.x()->array(), zv = z.x()->array();
    std::span<double> eta = flow.viscosity().x()->mutable_array(),
                      tau = flow.yield_stress().x()->mutable_array();
    for (std::size_t i = 0; i < pe.size(); ++i)
    {
      const EnhancedBingham& law = _zone_rheology.at(std::size_t(std::lround(zv[i])));
      eta[i] = law.viscosity(pe[i]);
      tau[i] = law.yield_stress(pe[i]);
    }
  }
  else
    _rheology.fill(p_eff, flow.viscosity(), flow.yield_stress());
  timings.rheology += seconds_since(t0);
}

double PlaneSoil::springline_stress(const PipeProbes& probes) const
{
  const auto& p = probes.effective_stress;
  return _half ? p[3] : 0.5 * (p[2] + p[3]);
}

double PlaneSoil::pipe_effective_stress(double t, double accepted, const PipeLocation&,
                                        LoopTimings&)
{
  // Extrapolated from the last accepted steps (advancing the 2D field to
  // every trial time would cost a solve each); trial_pipe_effective_stress
  // checks it once the field is there.
  return std::max(0.0, _pipe_p_eff + _pipe_p_eff_rate * (t - accepted));
}

std::optional<PipeStressChange> PlaneSoil::trial_pipe_effective_stress(const PipeLocation& pipe) const
{
  // (p' leaving 0 when the drainage reaches the pipe: the extrapolation
  // cannot foresee it)
  return PipeStressChange{_pipe_p_eff,
                          springline_stress(_model->probes(pipe.centre, pipe.radius))};
}

void PlaneSoil::correct_prediction(const PipeStressChange& change, double dt)
{
  _pipe_p_eff_rate = (change.trial - change.accepted) / dt;
}

void PlaneSoil::probe(StepRecord& rec, const PipeLocation& pipe, double, double dt)
{
  const PipeProbes probes = _model->probes(pipe.centre, pipe.radius);
  const auto& u = probes.excess_pore_pressure;
  rec.u_e_pipe_top = u[0];
  rec.u_e_pipe_invert = u[1];
  // The half tank has one springline (at +x; the other is its mirror image).
  rec.u_e_pipe_springline = {_half ? u[3] : u[2], u[3]};
  const double p_side = springline_stress(probes);
  if (dt > 0)
    _pipe_p_eff_rate = (p_side - _pipe_p_eff) / dt;
  _pipe_p_eff = p_side;
  rec.p_eff_pipe = p_side;
}

void PlaneSoil::commit(double) { _model->commit(); }

void PlaneSoil::save_state(io::StateArchive& a) const
{
  _model->save_state(a, "plane.");
  a.put("plane.pipe", std::vector<double>{_pipe_p_eff, _pipe_p_eff_rate});
}

void PlaneSoil::load_state(const io::StateArchive& a)
{
  _model->load_state(a, "plane.");
  const auto& pp = a.array("plane.pipe", 2);
  _pipe_p_eff = pp[0];
  _pipe_p_eff_rate = pp[1];
}

void PlaneSoil::summarise(io::Summary& s, const LoopTimings& tm) const
{
  const PlaneConsolidation& solver = _model->solver();
  s.set("wall_time_transport", tm.transport);
  s.set("max_sand_slip", _model->max_slip());
  s.set("degree_of_dissipation", solver.degree_of_dissipation());
  s.set("expelled_water", solver.expelled_water());
  s.set("volume_change", solver.volume_change());
  s.set("water_balance_error", water_balance_error(solver));
  s.set("max_water_correction", _model->max_water_correction());
  s.set("water_corrected", _model->water_corrected());
}

std::vector<std::pair<std::string, std::shared_ptr<const dolfinx::fem::Function<double>>>>
PlaneSoil::output_fields()
{
  std::vector<std::pair<std::string, std::shared_ptr<const dolfinx::fem::Function<double>>>> out;
  for (auto& f : _model->solver().output_fields())
    if (f->name != "p_eff")
      out.emplace_back(f->name == "u" ? "u_e" : f->name, f);
  return out;
}

void PlaneSoil::open_outputs(const SoilOutputs& o)
{
  _comm = o.comm;
  if (o.maps)
    _maps = o.table("maps.csv", {"t", "x", "y", "u_e", "p_eff", "tau_y", "eta", "zone"});
  // The water balance: through each drained boundary, and (zones) the
  // surface's share above each zone; the average degree of dissipation.
  std::vector<std::string> columns = {"t", "degree_of_dissipation", "volume_change",
                                      "expelled_water", "water_balance_error"};
  for (int tag : _plane.drained_tags)
    columns.push_back("expelled_" + boundary_name(tag));
  if (!_plane.zones.empty())
  {
    columns.push_back("expelled_surface_base");
    for (auto& z : _plane.zones)
      columns.push_back("expelled_surface_" + z.name);
  }
  _drainage = o.table("drainage.csv", columns);
}

void PlaneSoil::close_outputs()
{
  _maps.reset();
  _drainage.reset();
}

/// drainage.csv's row at `t`, with one warning the first time the water
/// balance is off.
void PlaneSoil::write_drainage(double t)
{
  const PlaneConsolidation& solver = _model->solver();
  const double balance = water_balance_error(solver);
  if (std::abs(balance) > water_balance_tolerance and !_balance_warned)
  {
    logger()->warn("t = {:.4g} s: the water balance of the plane re-consolidation is off by "
                   "{:.2g} % (volume change {:.6g} against water expelled {:.6g} m^2/m; "
                   "tolerance {:.2g} %): a tighter consolidation_time.newton_tolerance, or "
                   "report it (drainage.csv: water_balance_error)",
                   t, 100 * balance, solver.volume_change(), solver.expelled_water(),
                   100 * water_balance_tolerance);
    _balance_warned = true;
  }
  auto row = _drainage->row()
                 .set("t", t)
                 .set("degree_of_dissipation", solver.degree_of_dissipation())
                 .set("volume_change", solver.volume_change())
                 .set("expelled_water", solver.expelled_water())
                 .set("water_balance_error", balance);
  for (int tag : _plane.drained_tags)
    row.set("expelled_" + boundary_name(tag), solver.expelled_water(tag));
  if (!_plane.zones.empty())
  {
    row.set("expelled_surface_base", solver.expelled_water(meshing::BoundaryTag::free_surface, 0));
    for (std::size_t k = 0; k < _plane.zones.size(); ++k)
      row.set("expelled_surface_" + _plane.zones[k].name,
              solver.expelled_water(meshing::BoundaryTag::free_surface, int(k) + 1));
  }
  _drainage->write(row);
}

/// maps.csv at an output time: u_e, p', tau_y, eta, the zone at the nodes
/// (all in the re-consolidation's P1 space); drainage.csv's row.
void PlaneSoil::write_outputs(double t, FlowSolver& flow, dolfinx::fem::Function<double>& p_eff,
                              LoopTimings& timings)
{
  if (_drainage)
    write_drainage(t);
  if (!_maps)
    return;
  fill_rheology(t, flow, p_eff, timings); // at the nodes where they are now
  const PlaneConsolidation& solver = _model->solver();
  auto V = solver.space();
  auto in_space = [&](const dolfinx::fem::Function<double>& f)
  {
    auto g = std::make_shared<dolfinx::fem::Function<double>>(V);
    g->interpolate(f);
    return g;
  };
  std::shared_ptr<const dolfinx::fem::Function<double>> zone = solver.node_zone();
  if (!zone)
    zone = std::make_shared<dolfinx::fem::Function<double>>(V); // all 0
  io::write_nodal_map(_comm, *_maps, t,
                      {solver.excess_pore_pressure_function(), in_space(p_eff),
                       in_space(flow.yield_stress()), in_space(flow.viscosity()), zone},
                      {"u_e", "p_eff", "tau_y", "eta", "zone"});
}

} // namespace liquepipe
