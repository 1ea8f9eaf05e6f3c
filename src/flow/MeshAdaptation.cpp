#include "flow/MeshAdaptation.h"

#include "flow/BinghamStokes.h"
#include "common/Clock.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <queue>
#include <set>
#include <tuple>
#include <sstream>
#include <stdexcept>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/common/MPI.h>
#include <dolfinx/mesh/Geometry.h>
#include <dolfinx/mesh/Mesh.h>
#include <dolfinx/mesh/Topology.h>

namespace liquepipe
{
namespace
{
/// Rows of `stride` values whose first 3 are a triangle's vertex numbers:
/// put them in the lexicographic order of the sorted numbers, an order
/// that does not depend on how the mesh was partitioned or gathered.
void sort_by_vertex_numbers(std::vector<double>& rows, int stride)
{
  const std::size_t n = rows.size() / stride;
  std::vector<std::array<double, 3>> keys(n);
  for (std::size_t k = 0; k < n; ++k)
  {
    keys[k] = {rows[stride * k], rows[stride * k + 1], rows[stride * k + 2]};
    std::sort(keys[k].begin(), keys[k].end());
  }
  std::vector<std::size_t> order(n);
  for (std::size_t k = 0; k < n; ++k)
    order[k] = k;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return keys[a] < keys[b]; });
  std::vector<double> sorted(rows.size());
  for (std::size_t k = 0; k < n; ++k)
    std::copy_n(rows.data() + stride * order[k], stride, sorted.data() + stride * k);
  rows.swap(sorted);
}

/// Sizes that grow by at most `g` per unit length along the mesh edges:
/// h_v <= h_w + g |x_v - x_w| (a shortest-path sweep from the smallest sizes
/// outwards). A refined band then keeps a margin on either side, so that a
/// layer that moves by a cell on the next mesh is still resolved.
void limit_gradation(std::vector<double>& h,
                     const std::vector<std::tuple<std::int32_t, std::int32_t, double>>& edges,
                     double g)
{
  std::vector<std::vector<std::pair<std::int32_t, double>>> near(h.size());
  for (auto [a, b, l] : edges)
  {
    near[a].emplace_back(b, l);
    near[b].emplace_back(a, l);
  }
  using entry = std::pair<double, std::int32_t>;
  std::priority_queue<entry, std::vector<entry>, std::greater<entry>> queue;
  for (std::size_t v = 0; v < h.size(); ++v)
    queue.emplace(h[v], std::int32_t(v));
  while (!queue.empty())
  {
    auto [hv, v] = queue.top();
    queue.pop();
    if (hv > h[v])
      continue;
    for (auto [w, l] : near[v])
      if (hv + g * l < h[w])
      {
        h[w] = hv + g * l;
        queue.emplace(h[w], w);
      }
  }
}

/// A number in [-1, 1) from a triangle's vertex numbers (row[0..2]) and a
/// seed (splitmix64): the same for the same cell on any partition.
double unit_hash(const double* row, std::uint64_t seed)
{
  std::array<double, 3> ids = {row[0], row[1], row[2]};
  std::sort(ids.begin(), ids.end());
  std::uint64_t z = seed;
  for (double id : ids)
  {
    z += 0x9e3779b97f4a7c15ULL + std::uint64_t(id);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
  }
  return double(z >> 11) * 0x1.0p-52 - 1.0;
}
} // namespace

//-----------------------------------------------------------------------------
namespace
{
/// Rows of the cells of all ranks on rank 0 (empty elsewhere): per cell its
/// 3 vertex ids (input numbering: partition independent), the vertex
/// coordinates and the indicator.
constexpr int cell_stride = 10;
std::vector<double> gather_cells(const dolfinx::mesh::Mesh& mesh,
                                 std::span<const double> indicator)
{
  MPI_Comm comm = mesh.comm();
  const auto& dofmap = mesh.geometry().dofmap();
  std::span<const double> x = mesh.geometry().x();
  const std::vector<std::int64_t>& input_ids = mesh.geometry().input_global_indices();
  const std::int32_t n_cells = mesh.topology().index_map(2)->size_local();
  if (static_cast<std::int32_t>(indicator.size()) != n_cells)
    throw std::invalid_argument("size_map: one indicator value per owned cell expected");
  std::vector<double> local(cell_stride * n_cells);
  for (std::int32_t c = 0; c < n_cells; ++c)
  {
    auto nodes = dofmap.links(c); // P2 triangle: vertices first
    double* row = local.data() + cell_stride * c;
    for (int v = 0; v < 3; ++v)
    {
      row[v] = double(input_ids[nodes[v]]);
      row[3 + 2 * v] = x[3 * nodes[v]];
      row[4 + 2 * v] = x[3 * nodes[v] + 1];
    }
    row[9] = indicator[c];
  }
  const int size = dolfinx::MPI::size(comm);
  int n_local = int(local.size());
  std::vector<int> counts(size), offsets(size + 1, 0);
  MPI_Gather(&n_local, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm);
  for (int r = 0; r < size; ++r)
    offsets[r + 1] = offsets[r] + counts[r];
  std::vector<double> all(dolfinx::MPI::rank(comm) == 0 ? offsets[size] : 0);
  MPI_Gatherv(local.data(), n_local, MPI_DOUBLE, all.data(), counts.data(), offsets.data(),
              MPI_DOUBLE, 0, comm);
  return all;
}

/// The equidistribution of the gathered cells (rank 0): new sizes from the
/// indicator, the size ladder, the gradation limit and the count.
class Equidistribution
{
public:
  Equidistribution(std::vector<double> rows, const SizeMapParameters& p);
  /// Vertex sizes for level theta; returns the predicted cell count.
  double count(double theta);
  /// theta whose count meets `target` (on the ladder, or bisected exactly).
  double find_theta(double target);
  /// The "ST" list of the old triangles with their vertex sizes; the
  /// smallest size on the pipe circle.
  std::vector<double> triangles(std::array<double, 2> centre, double radius,
                                double& pipe_size) const;
  double indicator_sum = 0;

private:
  std::vector<double> _rows;
  const SizeMapParameters& _p;
  std::size_t _n;
  std::vector<double> _h, _eta, _vertex_size;
  double _eta_max = 0;
  std::vector<std::int32_t> _cell_vertices;
  std::vector<std::tuple<std::int32_t, std::int32_t, double>> _edges;

  double new_size(std::size_t k, double theta) const
  {
    double ratio = _eta[k] > 0 ? std::pow(theta / _eta[k], 1 / _p.exponent) : _p.max_coarsening;
    ratio = std::clamp(ratio, 1 / _p.max_refinement, _p.max_coarsening);
    return std::clamp(_h[k] * ratio, _p.min_size, _p.max_size);
  }
  /// The rungs of the size ladder (monotone, so the minimum over the cells
  /// around a vertex commutes with it).
  double on_ladder(double size) const
  {
    const double L = _p.steps_per_octave;
    if (L <= 0)
      return size;
    return std::clamp(std::exp2(std::round(L * std::log2(size)) / L), _p.min_size, _p.max_size);
  }
  void number_vertices();
};

Equidistribution::Equidistribution(std::vector<double> rows, const SizeMapParameters& p)
    : _rows(std::move(rows)), _p(p), _n(_rows.size() / cell_stride), _h(_n), _eta(_n)
{
  sort_by_vertex_numbers(_rows, cell_stride);
  for (std::size_t k = 0; k < _n; ++k)
  {
    const double* row = _rows.data() + cell_stride * k;
    const double area = 0.5 * std::abs((row[5] - row[3]) * (row[8] - row[4])
                                       - (row[7] - row[3]) * (row[6] - row[4]));
    // Edge of the equilateral triangle of that area: gmsh's notion of size.
    _h[k] = std::sqrt(4 * area / std::sqrt(3.0));
    _eta[k] = std::max(row[9], 0.0);
    if (p.indicator_perturbation != 0)
      _eta[k] *= 1 + p.indicator_perturbation * unit_hash(row, p.perturbation_seed);
    _eta_max = std::max(_eta_max, _eta[k]);
    indicator_sum += _eta[k];
  }
  number_vertices();
}

/// Vertices numbered 0..nv-1 once (input ids are global and unique), and
/// the old mesh's edges (each once, in a fixed order) for the gradation.
void Equidistribution::number_vertices()
{
  std::map<std::int64_t, std::int32_t> index;
  _cell_vertices.resize(3 * _n);
  for (std::size_t k = 0; k < _n; ++k)
    for (int v = 0; v < 3; ++v)
    {
      auto [it, fresh] = index.emplace(std::int64_t(_rows[cell_stride * k + v]),
                                       std::int32_t(index.size()));
      _cell_vertices[3 * k + v] = it->second;
    }
  _vertex_size.resize(index.size());
  if (!(_p.gradation > 0))
    return;
  std::vector<std::array<double, 2>> xv(index.size());
  for (std::size_t k = 0; k < _n; ++k)
    for (int v = 0; v < 3; ++v)
      xv[_cell_vertices[3 * k + v]]
          = {_rows[cell_stride * k + 3 + 2 * v], _rows[cell_stride * k + 4 + 2 * v]};
  std::set<std::pair<std::int32_t, std::int32_t>> seen;
  for (std::size_t k = 0; k < _n; ++k)
    for (int v = 0; v < 3; ++v)
    {
      std::int32_t a = _cell_vertices[3 * k + v], b = _cell_vertices[3 * k + (v + 1) % 3];
      if (a > b)
        std::swap(a, b);
      if (seen.emplace(a, b).second)
        _edges.emplace_back(a, b, std::hypot(xv[a][0] - xv[b][0], xv[a][1] - xv[b][1]));
    }
}

/// Vertex sizes: the minimum over the adjacent cells (gmsh interpolates them
/// linearly), the gradation limit, the ladder; the predicted count
/// integrates 1/h^2 over the old cells (a cell of size h covers sqrt(3)/4 h^2).
double Equidistribution::count(double theta)
{
  std::fill(_vertex_size.begin(), _vertex_size.end(), std::numeric_limits<double>::infinity());
  for (std::size_t k = 0; k < _n; ++k)
  {
    const double hk = new_size(k, theta);
    for (int v = 0; v < 3; ++v)
      _vertex_size[_cell_vertices[3 * k + v]] = std::min(_vertex_size[_cell_vertices[3 * k + v]], hk);
  }
  if (_p.gradation > 0)
    limit_gradation(_vertex_size, _edges, _p.gradation);
  for (double& hv : _vertex_size)
    hv = on_ladder(hv);
  double cells = 0;
  for (std::size_t k = 0; k < _n; ++k)
  {
    double inv = 0;
    for (int v = 0; v < 3; ++v)
    {
      const double hv = _vertex_size[_cell_vertices[3 * k + v]];
      inv += 1 / (3 * hv * hv);
    }
    cells += _h[k] * _h[k] * inv; // area * 4/sqrt(3) * mean(1/h^2)
  }
  return cells;
}

/// The predicted count falls monotonically with theta. Without the ladder:
/// bisect log theta to the exact target. With it: theta on its own ladder
/// 2^(j/J), an integer bisection for the first rung at or below the target,
/// then the nearer (in log) of it and the rung before; the bracket may depend
/// on eta_max, the rung found does not (the predicate is monotone in j).
double Equidistribution::find_theta(double target)
{
  const double L = _p.steps_per_octave;
  if (L <= 0)
  {
    const double top = std::log(std::max(_eta_max, 1e-300));
    double lo = top - 200, hi = top + 50;
    for (int it = 0; it < 80; ++it)
    {
      const double mid = 0.5 * (lo + hi);
      (count(std::exp(mid)) > target ? lo : hi) = mid;
    }
    return std::exp(0.5 * (lo + hi));
  }
  const double J = 4 * L;
  auto theta_of = [&](std::int64_t j) { return std::exp2(double(j) / J); };
  const double top = std::log2(std::max(_eta_max, 1e-300));
  std::int64_t lo = std::int64_t(std::floor(J * (top - 290)));
  std::int64_t hi = std::int64_t(std::ceil(J * (top + 75)));
  if (count(theta_of(lo)) <= target)
    hi = lo;
  while (hi - lo > 1)
  {
    const std::int64_t mid = lo + (hi - lo) / 2;
    (count(theta_of(mid)) > target ? lo : hi) = mid;
  }
  const double above = count(theta_of(hi - 1));
  const double at = count(theta_of(hi));
  return theta_of(std::abs(std::log(above / target)) < std::abs(std::log(at / target)) ? hi - 1
                                                                                       : hi);
}

std::vector<double> Equidistribution::triangles(std::array<double, 2> centre, double radius,
                                                double& pipe_size) const
{
  pipe_size = std::numeric_limits<double>::infinity();
  std::vector<double> t;
  t.reserve(12 * _n);
  for (std::size_t k = 0; k < _n; ++k)
  {
    const double* row = _rows.data() + cell_stride * k;
    for (int v = 0; v < 3; ++v)
      t.push_back(row[3 + 2 * v]);
    for (int v = 0; v < 3; ++v)
      t.push_back(row[4 + 2 * v]);
    for (int v = 0; v < 3; ++v)
      t.push_back(0.0);
    for (int v = 0; v < 3; ++v)
    {
      const double hv = _vertex_size[_cell_vertices[3 * k + v]];
      t.push_back(hv);
      const double d = std::hypot(row[3 + 2 * v] - centre[0], row[4 + 2 * v] - centre[1]);
      if (std::abs(d - radius) <= 1e-6 * radius)
        pipe_size = std::min(pipe_size, hv);
    }
  }
  return t;
}
} // namespace

SizeMap size_map(const dolfinx::mesh::Mesh& mesh, std::span<const double> indicator,
                 std::int64_t target_cells, std::array<double, 2> centre, double radius,
                 const SizeMapParameters& p)
{
  MPI_Comm comm = mesh.comm();
  std::vector<double> rows = gather_cells(mesh, indicator);
  SizeMap out;
  double header[3] = {0, 0, 0}; // pipe size, predicted cells, indicator sum
  auto triangles = std::make_shared<std::vector<double>>();
  if (dolfinx::MPI::rank(comm) == 0)
  {
    Equidistribution e(std::move(rows), p);
    const double theta = e.find_theta(double(target_cells));
    header[1] = e.count(theta);
    *triangles = e.triangles(centre, radius, header[0]);
    header[2] = e.indicator_sum;
  }
  MPI_Bcast(header, 3, MPI_DOUBLE, 0, comm);
  out.triangles = triangles;
  out.pipe_size = header[0];
  out.predicted_cells = std::int64_t(std::llround(header[1]));
  out.indicator_sum = header[2];
  return out;
}

//-----------------------------------------------------------------------------
void MeshSequenceParameters::validate() const
{
  auto fail = [](const std::string& m) { throw std::invalid_argument(m); };
  if (coarse_levels < 0 or coarse_levels > 6)
    fail("coarse_levels = " + std::to_string(coarse_levels)
         + " is invalid: allowed range is [0, 6]");
  if (adapt_cycles < 0 or adapt_cycles > 12)
    fail("adapt_cycles = " + std::to_string(adapt_cycles)
         + " is invalid: allowed range is [0, 12]");
  if (coarse_levels > 0 and adapt_cycles > 0)
    fail("coarse_levels and adapt_cycles cannot be combined: an adaptive "
         "sequence already starts on a coarse mesh (the scene's)");
  if (target_unknowns < 0)
    fail("target_unknowns = " + std::to_string(target_unknowns) + " must be >= 0");
  if (!(count_tolerance >= 0.01 and count_tolerance <= 1))
    fail("count_tolerance must lie in [0.01, 1]");
  if (!(intermediate_rtol > 0 and intermediate_rtol < 1))
    fail("intermediate_rtol must lie in (0, 1)");
  if (!(sizes.exponent >= 0.5 and sizes.exponent <= 8))
    fail("exponent must lie in [0.5, 8]");
  if (sizes.steps_per_octave < 0 or sizes.steps_per_octave > 64)
    fail("size steps per octave must lie in [0, 64]");
  if (!(sizes.max_refinement >= 1 and sizes.max_refinement <= 16)
      or !(sizes.max_coarsening >= 1 and sizes.max_coarsening <= 16))
    fail("max_refinement and max_coarsening must lie in [1, 16]");
}

std::string MeshSequenceParameters::describe() const
{
  std::ostringstream s;
  if (coarse_levels > 0)
    s << "mesh sequencing: " << coarse_levels
      << " coarser level(s) first (sizes x2 each), intermediate rtol "
      << intermediate_rtol;
  else if (adapt_cycles > 0)
    s << "adaptive meshes: " << adapt_cycles << " cycle(s) to "
      << (target_unknowns > 0 ? std::to_string(target_unknowns) + " unknowns"
                              : std::string("2x the unknowns per cycle"))
      << ", indicator exponent " << sizes.exponent << ", intermediate rtol "
      << intermediate_rtol;
  else
    s << "one mesh (the scene's)";
  return s.str();
}

int SequencedSolve::total_iterations() const
{
  int n = 0;
  for (const auto& l : levels)
    n += l.stats.newton_iterations;
  return n;
}

//-----------------------------------------------------------------------------
MeshLevel solve_on(const meshing::Domain& domain, const FlowSolver& from,
                   const FlowParameters& flow, const CaseSetup& setup,
                   std::unique_ptr<FlowSolver>& solver)
{
  MeshLevel level;
  // The regularised solver in a sequence; the method's own in drag --verify.
  solver = make_flow_solver(domain, flow);
  setup(*solver);
  const auto t0 = Clock::now();
  solver->initial_guess_from(from);
  // The case (velocity, regularisation) is the setup's, not the source's.
  setup(*solver);
  level.transfer_seconds = seconds_since(t0);
  level.stats = solver->solve();
  level.reaction = solver->pipe_force().reaction;
  level.unknowns = solver->num_dofs();
  std::int64_t cells = domain.mesh->topology().index_map(2)->size_local();
  MPI_Allreduce(MPI_IN_PLACE, &cells, 1, MPI_INT64_T, MPI_SUM, domain.mesh->comm());
  level.cells = cells;
  return level;
}

SequencedSolve solve_sequence(const MeshBuilder& build, const meshing::Domain& start,
                              const FlowParameters& flow,
                              const MeshSequenceParameters& seq,
                              const CaseSetup& setup,
                              const std::function<void(const MeshLevel&)>& on_level,
                              bool solve_final)
{
  seq.validate();
  SequencedSolve result;
  FlowParameters loose = flow;
  loose.newton.rtol = std::max(flow.newton.rtol, seq.intermediate_rtol);
  // 3 V + 2 E: the P2/P1 Taylor-Hood unknowns of a mesh (collective).
  auto entities_of = [](const meshing::Domain& d)
  {
    auto& topology = d.mesh->topology_mutable();
    topology.create_entities(1);
    return 3 * topology.index_map(0)->size_global()
           + 2 * topology.index_map(1)->size_global();
  };
  auto cells_of = [](const meshing::Domain& d)
  {
    std::int64_t n = d.mesh->topology().index_map(2)->size_local();
    MPI_Allreduce(MPI_IN_PLACE, &n, 1, MPI_INT64_T, MPI_SUM, d.mesh->comm());
    return n;
  };
  // One level: mesh (unless given), initial guess from the last level, solve.
  std::unique_ptr<FlowSolver> previous;
  auto run_level = [&](const meshing::Domain& domain, double mesh_seconds,
                       const std::string& kind, bool last)
  {
    std::unique_ptr<FlowSolver> solver;
    MeshLevel level;
    if (last and !solve_final)
    {
      level.kind = "final";
      level.mesh_seconds = mesh_seconds;
      level.unknowns = entities_of(domain);
      level.cells = cells_of(domain);
      result.levels.push_back(level);
      return;
    }
    if (previous)
      level = solve_on(domain, *previous, last ? flow : loose, setup, solver);
    else
    {
      solver = std::make_unique<BinghamStokes>(domain, last ? flow : loose);
      setup(*solver);
      level.stats = solver->solve();
      level.reaction = solver->pipe_force().reaction;
      level.unknowns = solver->num_dofs();
      level.cells = cells_of(domain);
    }
    level.kind = last ? "final" : kind;
    level.mesh_seconds = mesh_seconds;
    result.levels.push_back(level);
    previous = std::move(solver);
    if (on_level)
      on_level(result.levels.back());
  };

  if (seq.adapt_cycles == 0)
  {
    for (int k = seq.coarse_levels; k >= 1; --k)
    {
      const auto t0 = Clock::now();
      meshing::Domain d = build(std::ldexp(1.0, k), nullptr);
      run_level(d, seconds_since(t0), "coarse", false);
    }
    run_level(start, 0.0, "coarse", true);
    result.domain = start;
  }
  else
  {
    run_level(start, 0.0, "coarse", false); // (the scene's own mesh, not yet adapted)
    meshing::Domain domain = start;
    const std::int64_t n0 = result.levels.back().unknowns;
    double overshoot = 1;
    for (int cycle = 1; cycle <= seq.adapt_cycles; ++cycle)
    {
      const auto t0 = Clock::now();
      std::vector<double> eta = previous->cell_error_indicator();
      double sum = 0;
      for (double e : eta)
        sum += e;
      MPI_Allreduce(MPI_IN_PLACE, &sum, 1, MPI_DOUBLE, MPI_SUM, domain.mesh->comm());
      result.levels.back().indicator_sum = sum;
      // Unknowns grow geometrically from the first mesh to the target.
      // With `repeat_final`, the last cycles stay at the target size: the
      // mesh is re-placed from a solution that resolves its own layers.
      const int growing = std::max(1, seq.adapt_cycles - seq.repeat_final);
      const double growth
          = seq.target_unknowns > 0
                ? std::pow(double(seq.target_unknowns) / n0, 1.0 / growing)
                : 2.0;
      const double target_unknowns = n0 * std::pow(growth, std::min(cycle, growing));
      // Unknowns per cell and per vertex-and-edge of the latest mesh: the
      // cell count to ask gmsh for, and the unknowns a new mesh will have
      // before a solver is built on it (3 V + 2 E are the Taylor-Hood P2/P1
      // dofs; the ratio covers other formulations).
      const MeshLevel& last = result.levels.back();
      const double unknowns_per_cell = double(last.unknowns) / double(last.cells);
      const double unknowns_per_entity = double(last.unknowns) / double(entities_of(domain));
      const double target_cells = std::max(8.0, target_unknowns / unknowns_per_cell);
      // gmsh makes more or fewer cells than the size map predicts (varying
      // from mesh to mesh): the ratio seen last corrects the
      // request, and a mesh whose unknowns fall outside the band
      // count_tolerance around the target is made again at once with the
      // request corrected by what gmsh made (meshing is cheap next to a
      // solve). The final count is then a property of the target, not of
      // the last cycle's ratio.
      const meshing::Domain old = domain;
      double request = target_cells / overshoot;
      for (int attempt = 1;; ++attempt)
      {
        SizeMap map = size_map(*old.mesh, eta, std::max<std::int64_t>(8, std::llround(request)),
                               old.pipe_centre, old.pipe_radius, seq.sizes);
        domain = build(1.0, &map);
        overshoot = double(cells_of(domain))
                    / double(std::max<std::int64_t>(map.predicted_cells, 1));
        const double made = unknowns_per_entity * double(entities_of(domain));
        if (attempt == 3 or std::abs(made / target_unknowns - 1) <= seq.count_tolerance)
          break;
        request *= target_unknowns / made;
      }
      run_level(domain, seconds_since(t0), "adapted", cycle == seq.adapt_cycles);
    }
    result.domain = domain;
  }
  result.converged = result.levels.size() >= 2 and !solve_final
                         ? result.levels[result.levels.size() - 2].stats.converged
                         : result.levels.back().stats.converged;
  result.flow = std::move(previous);
  return result;
}

} // namespace liquepipe
