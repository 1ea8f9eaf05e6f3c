#include "pipe/MovingPlaneConsolidation.h"

#include "ale/StateTransfer.h"
#include "common/Log.h"
#include "common/fem_names.h"
#include "format/Results.h"
#include "format/StateArchive.h"

#include <basix/quadrature.h>

#include <chrono>
#include <cmath>
#include <limits>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/la/Vector.h>
#include <dolfinx/mesh/Mesh.h>
#include <dolfinx/mesh/MeshTags.h>

namespace liquepipe
{

namespace
{
using clock = std::chrono::steady_clock;
double seconds_since(clock::time_point t)
{
  return std::chrono::duration<double>(clock::now() - t).count();
}

std::int32_t owned_size(const PlaneConsolidation& s)
{
  return s.space()->dofmap()->index_map->size_local();
}
} // namespace

MovingPlaneConsolidation::MovingPlaneConsolidation(const meshing::Domain& domain,
                                                   const ConsolidationParameters& parameters,
                                                   double surface_elevation,
                                                   const PlaneSoilParameters& plane,
                                                   double start_time)
    : _parameters(parameters), _plane(plane), _surface_elevation(surface_elevation)
{
  _layout.base = _parameters;
  _layout.zones = _plane.zones;
  {
    // The zones inside the mesh's bounding box, not overlapping.
    std::span<const double> x = domain.mesh->geometry().x();
    std::array<double, 2> lo = {1e300, 1e300}, hi = {-1e300, -1e300};
    for (std::size_t i = 0; i < x.size(); i += 3)
      for (int c = 0; c < 2; ++c)
        lo[c] = std::min(lo[c], x[i + c]), hi[c] = std::max(hi[c], x[i + c]);
    MPI_Allreduce(MPI_IN_PLACE, lo.data(), 2, MPI_DOUBLE, MPI_MIN, domain.mesh->comm());
    MPI_Allreduce(MPI_IN_PLACE, hi.data(), 2, MPI_DOUBLE, MPI_MAX, domain.mesh->comm());
    // (a half tank's zones may reach into its mirror image)
    lo[0] -= hi[0] - lo[0];
    _layout.validate(lo, hi);
  }
  _solver = std::make_unique<PlaneConsolidation>(domain.mesh, *domain.facet_tags, _parameters,
                                                 _surface_elevation, _plane.drained_tags,
                                                 &_layout);
  if (start_time > 0)
  {
    // As the column model: stepped while the soil re-consolidates, then
    // held; listening to SIGINT/SIGTERM (before the run's first step).
    const auto t0 = clock::now();
    MPI_Comm comm = domain.mesh->comm();
    _steps = _solver
                 ->advance_or_hold(start_time, "consolidation.start_time", 50000,
                                   [comm]
                                   {
                                     io::throw_if_interrupted(
                                         comm, "stepping the plane re-consolidation to "
                                               "consolidation.start_time");
                                   })
                 .steps;
    _timings.diffusion += seconds_since(t0);
  }
  _committed_time = _solver->time();
  commit();
}

MovingPlaneConsolidation::~MovingPlaneConsolidation() = default;

void MovingPlaneConsolidation::commit()
{
  _solver->checkpoint();
  _x_committed = _solver->space()->tabulate_dof_coordinates(false);
  _committed_volume_change = _solver->volume_change();
  _committed_time = _solver->time();
  _committed_steps = _steps;
  _tentative = false;
}

namespace
{
/// @brief Correct strains interpolated onto `target`'s nodes so that each
/// node holds the water the old state had around it: with I the new mesh's
/// P1 interpolant of the values and phi_v its hat functions,
///     eps_v += int psi_v (eps_old - I) dA / int phi_v dA,
/// psi_v = phi_v plus an equal share of the drained vertices' phi in each
/// cell (a drained node holds no strain: what the old state had there goes
/// to its neighbours). Where the fields are smooth the correction is of the
/// interpolation's order; where a thin layer (a drained boundary's) is
/// under-resolved it puts back the water the interpolation moved or made,
/// where it was. Integrals by a degree-6 rule on the new cells, eps_old at
/// the rule's points by `old_at` (a PointEvaluator on the old mesh).
/// Collective.
void conserve_locally(const PlaneConsolidation& target,
                      std::vector<const dolfinx::fem::Function<double>*> old_fields,
                      const dolfinx::mesh::Mesh& old_mesh, std::vector<std::vector<double>>& values)
{
  // (old_fields[0] is a P1 field, for the evaluator's weights; the others
  // are the old values of `values`, in order)
  const auto V = target.space();
  const auto& mesh = *V->mesh();
  const auto& cmap = mesh.geometry().cmap();
  const auto [X, weights] = basix::quadrature::make_quadrature(basix::cell::type::triangle, 6);
  const std::size_t nq = weights.size();
  const auto shape = cmap.tabulate_shape(1, nq);
  std::vector<double> basis(shape[0] * shape[1] * shape[2] * shape[3]);
  cmap.tabulate(1, X, {nq, 2}, basis);
  const std::size_t ng = shape[2];
  auto N = [&](int d, std::size_t q, std::size_t k) { return basis[(d * nq + q) * ng + k]; };
  const int tdim = mesh.topology().dim();
  const std::int32_t cells = mesh.topology().index_map(tdim)->size_local();
  const auto& gdofs = mesh.geometry().dofmap();
  std::span<const double> gx = mesh.geometry().x();
  // Quadrature points and weights (w |J|) of every owned cell.
  std::vector<double> points(3 * cells * nq, 0.0), dA(cells * nq);
  for (std::int32_t c = 0; c < cells; ++c)
  {
    auto g = gdofs.links(c);
    for (std::size_t q = 0; q < nq; ++q)
    {
      double x = 0, y = 0, J[2][2] = {{0, 0}, {0, 0}};
      for (std::size_t k = 0; k < ng; ++k)
      {
        const double xk = gx[3 * g[k]], yk = gx[3 * g[k] + 1];
        x += N(0, q, k) * xk, y += N(0, q, k) * yk;
        for (int d = 0; d < 2; ++d)
          J[0][d] += N(d + 1, q, k) * xk, J[1][d] += N(d + 1, q, k) * yk;
      }
      points[3 * (c * nq + q)] = x, points[3 * (c * nq + q) + 1] = y;
      dA[c * nq + q] = weights[q] * std::abs(J[0][0] * J[1][1] - J[0][1] * J[1][0]);
    }
  }
  const PointEvaluator at(old_mesh, points);
  std::vector<std::vector<double>> old_values = at.evaluate_vertex_fields(old_fields, true);
  old_values.erase(old_values.begin());
  old_fields.erase(old_fields.begin());
  std::vector<char> drained(V->dofmap()->index_map->size_local()
                                + V->dofmap()->index_map->num_ghosts(),
                            0);
  for (auto d : target.drained_dofs())
    drained[d] = 1;
  const std::int32_t n = V->dofmap()->index_map->size_local();
  for (std::size_t j = 0; j < old_fields.size(); ++j)
  {
    dolfinx::fem::Function<double> interpolant(V), change(V), area(V);
    std::copy(values[j].begin(), values[j].end(), interpolant.x()->mutable_array().begin());
    interpolant.x()->scatter_fwd();
    std::span<const double> I = interpolant.x()->array();
    std::span<double> R = change.x()->mutable_array(), A = area.x()->mutable_array();
    for (std::int32_t c = 0; c < cells; ++c)
    {
      auto dofs = V->dofmap()->cell_dofs(c);
      int wet = 0;
      for (auto d : dofs)
        wet += !drained[d];
      for (std::size_t q = 0; q < nq; ++q)
      {
        // P1 hat functions at the rule's points (basix's vertex order).
        const double xi = X[2 * q], eta = X[2 * q + 1];
        const double phi[3] = {1 - xi - eta, xi, eta};
        double here = 0, dry = 0;
        for (int v = 0; v < 3; ++v)
          here += phi[v] * I[dofs[v]], dry += drained[dofs[v]] ? phi[v] : 0.0;
        const double missing = (old_values[j][c * nq + q] - here) * dA[c * nq + q];
        for (int v = 0; v < 3; ++v)
        {
          A[dofs[v]] += phi[v] * dA[c * nq + q];
          if (!drained[dofs[v]] and wet > 0)
            R[dofs[v]] += (phi[v] + dry / wet) * missing;
        }
      }
    }
    change.x()->scatter_rev(std::plus<double>());
    area.x()->scatter_rev(std::plus<double>());
    for (std::int32_t i = 0; i < n; ++i)
      if (!drained[i] and A[i] > 0)
        values[j][i] += R[i] / A[i];
  }
}
} // namespace

namespace
{
/// From values of k nodal fields followed by their k sided versions at the
/// owned nodes of `target`: a node inside a zone takes the sided value (the
/// side of the cell the point lies in, which is the node's zone: the
/// outlines are mesh curves on every mesh), a node on an outline the nodal
/// one (its strain is the mean over its sides).
std::vector<std::vector<double>> pick_sides(const PlaneConsolidation& target,
                                            std::vector<std::vector<double>> both)
{
  const std::size_t k = both.size() / 2;
  std::vector<std::vector<double>> values(both.begin(), both.begin() + k);
  for (std::size_t j = 0; j < k; ++j)
    for (std::size_t i = 0; i < values[j].size(); ++i)
      if (!target.on_outline(i))
        values[j][i] = both[k + j][i];
  return values;
}

/// `nodal` per cell at its vertices in the space of `offset`, plus
/// `offset`: a nodal field with the sides of its outline nodes.
std::shared_ptr<dolfinx::fem::Function<double>>
with_sides(const dolfinx::fem::Function<double>& nodal, const dolfinx::fem::Function<double>& offset)
{
  auto W = offset.function_space();
  auto f = std::make_shared<dolfinx::fem::Function<double>>(W);
  std::span<double> a = f->x()->mutable_array();
  std::span<const double> n = nodal.x()->array(), o = offset.x()->array();
  const auto& mesh = *W->mesh();
  const std::int32_t cells = mesh.topology().index_map(mesh.topology().dim())->size_local();
  for (std::int32_t c = 0; c < cells; ++c)
  {
    auto dv = nodal.function_space()->dofmap()->cell_dofs(c), dw = W->dofmap()->cell_dofs(c);
    for (std::size_t k = 0; k < dw.size(); ++k)
      a[dw[k]] = n[dv[k]] + o[dw[k]];
  }
  return f;
}
} // namespace

void MovingPlaneConsolidation::carry(PlaneConsolidation& target, std::span<const double> points)
{
  // The committed state of the current solver, as the nodes hold it now
  // (its values computed with the nodes at _x_committed).
  const auto fields = _solver->material_state(_x_committed);
  // The strains as the storage term holds them: on a zone outline one value
  // per side (they jump there).
  const auto sided = _solver->sided_strains();
  PointEvaluator at(*_solver->mesh(), points);
  std::vector<std::vector<double>> values = pick_sides(
      target, at.evaluate_vertex_fields({fields[0].get(), fields[1].get(), sided[0].get(),
                                         sided[1].get()},
                                        true));
  conserve_locally(target, {fields[0].get(), sided[0].get(), sided[1].get()}, *_solver->mesh(),
                   values);
  record_correction(target.set_material_state(values, _committed_volume_change),
                    "transfer onto the new mesh");
}

void MovingPlaneConsolidation::record_correction(double factor, const char* what)
{
  _water_corrected += std::abs(factor - 1) * std::abs(_committed_volume_change);
  if (factor != 1)
    logger()->debug("plane re-consolidation: the {} kept the water by scaling the strains by "
                    "{:.6f}",
                    what, factor);
  _max_correction = std::max(_max_correction, std::abs(factor - 1));
}

namespace
{
/// The smallest and largest value of `f` over the cells around each node
/// (owned and ghosts, whole patches across ranks). Collective.
std::array<dolfinx::fem::Function<double>, 2> patch_range(const dolfinx::fem::Function<double>& f)
{
  auto V = f.function_space();
  std::array<dolfinx::fem::Function<double>, 2> range{dolfinx::fem::Function<double>(V),
                                                      dolfinx::fem::Function<double>(V)};
  std::span<double> lo = range[0].x()->mutable_array(), hi = range[1].x()->mutable_array();
  std::fill(lo.begin(), lo.end(), std::numeric_limits<double>::max());
  std::fill(hi.begin(), hi.end(), std::numeric_limits<double>::lowest());
  std::span<const double> a = f.x()->array();
  const auto& dofmap = *V->dofmap();
  const int tdim = V->mesh()->topology().dim();
  const std::int32_t cells = V->mesh()->topology().index_map(tdim)->size_local();
  for (std::int32_t c = 0; c < cells; ++c)
  {
    auto dofs = dofmap.cell_dofs(c);
    double cmin = std::numeric_limits<double>::max(), cmax = std::numeric_limits<double>::lowest();
    for (auto d : dofs)
      cmin = std::min(cmin, a[d]), cmax = std::max(cmax, a[d]);
    for (auto d : dofs)
      lo[d] = std::min(lo[d], cmin), hi[d] = std::max(hi[d], cmax);
  }
  range[0].x()->scatter_rev([](double x, double y) { return std::min(x, y); });
  range[1].x()->scatter_rev([](double x, double y) { return std::max(x, y); });
  range[0].x()->scatter_fwd();
  range[1].x()->scatter_fwd();
  return range;
}
} // namespace

void MovingPlaneConsolidation::transport(const std::vector<double>& departure)
{
  // BFECC (back and forth error compensation and correction; Dupont &
  // Liu 2003, with the limiter of Selle et al. 2008): with E the
  // semi-Lagrangian step (interpolation at x - delta) and E* its reverse (at
  // x + delta), phi_new = E(phi + (phi - E*(E(phi)))/2), second order where
  // the field is smooth; where that value leaves the range of phi around
  // the departure point, the first-order E(phi). One linear interpolation
  // alone diffuses as h |delta| (1 - |delta|/h) per step.
  const std::int32_t n = owned_size(*_solver);
  std::vector<double> arrival(departure.size());
  const std::vector<double> x = _solver->space()->tabulate_dof_coordinates(false);
  for (std::int32_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c)
      arrival[3 * i + c] = 2 * x[3 * i + c] - departure[3 * i + c];
  const PointEvaluator back(*_solver->mesh(), departure), forth(*_solver->mesh(), arrival);
  auto as_function = [&](const std::vector<double>& owned)
  {
    dolfinx::fem::Function<double> f(_solver->space());
    std::copy(owned.begin(), owned.end(), f.x()->mutable_array().begin());
    f.x()->scatter_fwd();
    return f;
  };
  // All fields at once (one pull-back per point for every field and pass).
  // Each pass samples a nodal field and its sided version (the strains jump
  // at zone outlines: a node inside a zone takes its zone's side, one on an
  // outline the nodal value; the sides' offsets of the committed state are
  // kept through the passes).
  const auto phi = _solver->material_state(_x_committed);
  const std::size_t k = phi.size();
  const auto sided = _solver->sided_strains();
  std::vector<std::shared_ptr<dolfinx::fem::Function<double>>> offsets;
  for (std::size_t j = 0; j < k and _solver->has_outlines(); ++j)
  {
    auto o = std::make_shared<dolfinx::fem::Function<double>>(sided[j]->function_space());
    const auto zero = std::make_shared<dolfinx::fem::Function<double>>(sided[j]->function_space());
    // (offset = sided - nodal, per cell at its vertices)
    const auto nodal_here = with_sides(*phi[j], *zero);
    std::span<double> a = o->x()->mutable_array();
    for (std::size_t i = 0; i < a.size(); ++i)
      a[i] = sided[j]->x()->array()[i] - nodal_here->x()->array()[i];
    offsets.push_back(o);
  }
  auto sample = [&](const PointEvaluator& at,
                    const std::vector<const dolfinx::fem::Function<double>*>& nodal,
                    const std::vector<const dolfinx::fem::Function<double>*>& extra = {})
  {
    if (!_solver->has_outlines())
    {
      std::vector<const dolfinx::fem::Function<double>*> all = nodal;
      all.insert(all.end(), extra.begin(), extra.end());
      return at.evaluate_vertex_fields(all, true);
    }
    std::vector<std::shared_ptr<dolfinx::fem::Function<double>>> sides;
    std::vector<const dolfinx::fem::Function<double>*> all = nodal;
    for (std::size_t j = 0; j < k; ++j)
      sides.push_back(with_sides(*nodal[j], *offsets[j]));
    for (auto& f : sides)
      all.push_back(f.get());
    all.insert(all.end(), extra.begin(), extra.end());
    std::vector<std::vector<double>> v = at.evaluate_vertex_fields(all, true);
    std::vector<std::vector<double>> rest(v.begin() + 2 * k, v.end());
    v.resize(2 * k);
    std::vector<std::vector<double>> picked = pick_sides(*_solver, std::move(v));
    picked.insert(picked.end(), rest.begin(), rest.end());
    return picked;
  };
  std::vector<dolfinx::fem::Function<double>> ranges;
  std::vector<const dolfinx::fem::Function<double>*> phi_ptr, range_ptr;
  for (auto& f : phi)
    phi_ptr.push_back(f.get());
  for (auto& f : phi)
    for (auto& r : patch_range(*f))
      ranges.push_back(std::move(r));
  for (auto& r : ranges)
    range_ptr.push_back(&r);
  // E(phi), and the range of phi around the departure points (lo, hi).
  const std::vector<std::vector<double>> first = sample(back, phi_ptr, range_ptr);
  std::vector<dolfinx::fem::Function<double>> moved;
  for (std::size_t j = 0; j < k; ++j)
    moved.push_back(as_function(first[j]));
  std::vector<const dolfinx::fem::Function<double>*> moved_ptr;
  for (auto& f : moved)
    moved_ptr.push_back(&f);
  // E*(E(phi)), then E(phi + (phi - E*(E(phi)))/2).
  const std::vector<std::vector<double>> there_and_back = sample(forth, moved_ptr);
  std::vector<dolfinx::fem::Function<double>> corrected;
  for (std::size_t j = 0; j < k; ++j)
  {
    std::vector<double> c(n);
    std::span<const double> a = phi[j]->x()->array();
    for (std::int32_t i = 0; i < n; ++i)
      c[i] = a[i] + 0.5 * (a[i] - there_and_back[j][i]);
    corrected.push_back(as_function(c));
  }
  std::vector<const dolfinx::fem::Function<double>*> corrected_ptr;
  for (auto& f : corrected)
    corrected_ptr.push_back(&f);
  std::vector<std::vector<double>> values = sample(back, corrected_ptr);
  for (std::size_t j = 0; j < k; ++j)
  {
    const std::vector<double>& lo = first[k + 2 * j];
    const std::vector<double>& hi = first[k + 2 * j + 1];
    for (std::int32_t i = 0; i < n; ++i)
      if (values[j][i] < lo[i] or values[j][i] > hi[i])
        values[j][i] = first[j][i];
  }
  record_correction(_solver->set_material_state(values, _plane.closed ? std::optional<double>(
                                                                            _committed_volume_change)
                                                                      : std::nullopt),
                    "transport");
}

void MovingPlaneConsolidation::move_to_mesh(const meshing::Domain& domain)
{
  const auto t0 = clock::now();
  if (_tentative)
    _solver->restore();
  auto next = std::make_unique<PlaneConsolidation>(domain.mesh, *domain.facet_tags, _parameters,
                                                   _surface_elevation, _plane.drained_tags,
                                                   &_layout);
  std::vector<double> x = next->space()->tabulate_dof_coordinates(false);
  x.resize(3 * owned_size(*next));
  carry(*next, x);
  next->continue_from(*_solver);
  next->restart_error_control(); // (interpolated: see there)
  _solver = std::move(next);
  commit();
  _timings.transfer += seconds_since(t0);
}

void MovingPlaneConsolidation::advance_to(double t, const dolfinx::fem::Function<double>* v)
{
  if (_tentative)
    _solver->restore();
  _tentative = false;
  _steps = _committed_steps;
  const double tau = t - _committed_time;
  // (The run's clock lands on breakpoints; a rounding difference is no step.)
  if (tau < -1e-12 * std::max(1.0, t))
    throw std::logic_error("MovingPlaneConsolidation::advance_to: back in time");
  if (tau <= 1e-12 * std::max(1.0, t))
    return; // the committed state
  _tentative = true;
  auto t0 = clock::now();
  // Where the sand at each node came from: x - delta, delta = v tau - (x -
  // x_committed) (the slip of the sand past the node). Nodes that did not
  // move and see no sand velocity keep their state (no interpolation).
  const std::int32_t n = owned_size(*_solver);
  std::vector<double> x = _solver->space()->tabulate_dof_coordinates(false);
  std::array<std::vector<double>, 2> velocity;
  if (v)
    for (int c = 0; c < 2; ++c)
    {
      const auto component = v->sub(c).collapse();
      dolfinx::fem::Function<double> nodal(_solver->space());
      nodal.interpolate(component);
      velocity[c].assign(nodal.x()->array().begin(), nodal.x()->array().begin() + n);
    }
  double slip[2] = {0, 0}; // of the sand past the nodes, of the nodes
  std::vector<double> departure(3 * n, 0.0);
  for (std::int32_t i = 0; i < n; ++i)
    for (int c = 0; c < 2; ++c)
    {
      const double moved = x[3 * i + c] - _x_committed[3 * i + c];
      const double d = (v ? velocity[c][i] * tau : 0.0) - moved;
      departure[3 * i + c] = x[3 * i + c] - d;
      slip[0] = std::max(slip[0], std::abs(d));
      slip[1] = std::max(slip[1], std::abs(moved));
    }
  MPI_Allreduce(MPI_IN_PLACE, slip, 2, MPI_DOUBLE, MPI_MAX, _solver->mesh()->comm());
  _max_slip = std::max(_max_slip, slip[0]);
  // Nothing moved (a pipe at rest): the state stays on its nodes.
  if (slip[0] > 0 or slip[1] > 0)
  {
    transport(departure);
    _solver->restart_error_control();
  }
  _timings.transport += seconds_since(t0);
  t0 = clock::now();
  _steps = _committed_steps + _solver->advance_to(t).steps;
  _timings.diffusion += seconds_since(t0);
}

PipeProbes MovingPlaneConsolidation::probes(std::array<double, 2> c, double r) const
{
  const std::array<std::array<double, 2>, 4> target
      = {{{c[0], c[1] + r}, {c[0], c[1] - r}, {c[0] - r, c[1]}, {c[0] + r, c[1]}}};
  const auto& dofs = _solver->boundary_dofs(meshing::BoundaryTag::pipe);
  const std::vector<double> x = _solver->space()->tabulate_dof_coordinates(false);
  const std::vector<double> p = _solver->effective_stress();
  std::span<const double> u = _solver->excess_pore_pressure_function()->x()->array();
  MPI_Comm comm = _solver->mesh()->comm();
  int rank;
  MPI_Comm_rank(comm, &rank);
  PipeProbes out;
  for (int k = 0; k < 4; ++k)
  {
    struct
    {
      double distance;
      int rank;
    } best{std::numeric_limits<double>::max(), rank};
    std::int32_t closest = -1;
    for (auto d : dofs)
    {
      const double dist = std::hypot(x[3 * d] - target[k][0], x[3 * d + 1] - target[k][1]);
      if (dist < best.distance)
      {
        best.distance = dist;
        closest = d;
      }
    }
    MPI_Allreduce(MPI_IN_PLACE, &best, 1, MPI_DOUBLE_INT, MPI_MINLOC, comm);
    double values[2] = {0, 0};
    if (best.rank == rank and closest >= 0)
      values[0] = u[closest], values[1] = p[closest];
    MPI_Allreduce(MPI_IN_PLACE, values, 2, MPI_DOUBLE, MPI_SUM, comm);
    out.excess_pore_pressure[k] = values[0];
    out.effective_stress[k] = values[1];
  }
  return out;
}

void MovingPlaneConsolidation::save_state(io::StateArchive& a, const std::string& prefix) const
{
  if (_tentative)
    throw std::logic_error("MovingPlaneConsolidation::save_state with a tentative state");
  _solver->save_state(a, prefix);
  a.put(prefix + "positions", _x_committed);
  a.put(prefix + "slip", std::vector<double>{_max_slip, double(_committed_steps)});
  a.put(prefix + "water",
        std::vector<double>{_max_correction, _committed_volume_change, _water_corrected});
  a.put(prefix + "timings",
        std::vector<double>{_timings.diffusion, _timings.transport, _timings.transfer});
}

void MovingPlaneConsolidation::load_state(const io::StateArchive& a, const std::string& prefix)
{
  _solver->load_state(a, prefix);
  _x_committed = a.array(prefix + "positions", _x_committed.size());
  const auto& slip = a.array(prefix + "slip", 2);
  _max_slip = slip[0];
  _steps = _committed_steps = int(slip[1]);
  const auto& tm = a.array(prefix + "timings", 3);
  _timings = {tm[0], tm[1], tm[2]};
  const auto& water = a.array(prefix + "water", 3);
  _max_correction = water[0];
  _water_corrected = water[2];
  _committed_volume_change = water[1]; // (of the state on its nodes: the mesh may not be there yet)
  _solver->checkpoint();
  _committed_time = _solver->time();
  _tentative = false;
}

} // namespace liquepipe
