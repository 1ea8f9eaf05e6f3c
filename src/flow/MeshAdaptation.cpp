#include "MeshAdaptation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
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
using clock = std::chrono::steady_clock;
double seconds_since(clock::time_point t0)
{
  return std::chrono::duration<double>(clock::now() - t0).count();
}
} // namespace

//-----------------------------------------------------------------------------
SizeMap size_map(const dolfinx::mesh::Mesh& mesh, std::span<const double> indicator,
                 std::int64_t target_cells, std::array<double, 2> centre,
                 double radius, const SizeMapParameters& p)
{
  MPI_Comm comm = mesh.comm();
  const int rank = dolfinx::MPI::rank(comm);
  const auto& geometry = mesh.geometry();
  const auto& dofmap = geometry.dofmap();
  std::span<const double> x = geometry.x();
  const std::vector<std::int64_t>& input_ids = geometry.input_global_indices();
  const std::int32_t n_cells = mesh.topology().index_map(2)->size_local();
  if (static_cast<std::int32_t>(indicator.size()) != n_cells)
    throw std::invalid_argument("size_map: one indicator value per owned cell expected");

  // Per cell: 3 vertex ids (input numbering: partition independent), the
  // vertex coordinates and the indicator.
  constexpr int stride = 10;
  std::vector<double> local(stride * n_cells);
  for (std::int32_t c = 0; c < n_cells; ++c)
  {
    auto nodes = dofmap.links(c); // P2 triangle: vertices first
    double* row = local.data() + stride * c;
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
  std::vector<double> all(rank == 0 ? offsets[size] : 0);
  MPI_Gatherv(local.data(), n_local, MPI_DOUBLE, all.data(), counts.data(),
              offsets.data(), MPI_DOUBLE, 0, comm);

  SizeMap out;
  double header[3] = {0, 0, 0}; // pipe size, predicted cells, indicator sum
  auto triangles = std::make_shared<std::vector<double>>();
  if (rank == 0)
  {
    const std::size_t n = all.size() / stride;
    std::vector<double> h(n), eta(n);
    double eta_max = 0, eta_sum = 0;
    for (std::size_t k = 0; k < n; ++k)
    {
      const double* row = all.data() + stride * k;
      const double area = 0.5 * std::abs((row[5] - row[3]) * (row[8] - row[4])
                                         - (row[7] - row[3]) * (row[6] - row[4]));
      // Edge of the equilateral triangle of that area: gmsh's notion of size.
      h[k] = std::sqrt(4 * area / std::sqrt(3.0));
      eta[k] = std::max(row[9], 0.0);
      eta_max = std::max(eta_max, eta[k]);
      eta_sum += eta[k];
    }
    auto new_size = [&](std::size_t k, double theta)
    {
      double ratio = eta[k] > 0 ? std::pow(theta / eta[k], 1 / p.exponent)
                                : p.max_coarsening;
      ratio = std::clamp(ratio, 1 / p.max_refinement, p.max_coarsening);
      return std::clamp(h[k] * ratio, p.min_size, p.max_size);
    };
    // Vertices numbered 0..nv-1 once (input ids are global and unique).
    std::map<std::int64_t, std::int32_t> index;
    std::vector<std::int32_t> cell_vertices(3 * n);
    for (std::size_t k = 0; k < n; ++k)
      for (int v = 0; v < 3; ++v)
      {
        auto [it, fresh] = index.emplace(std::int64_t(all[stride * k + v]),
                                         std::int32_t(index.size()));
        cell_vertices[3 * k + v] = it->second;
      }
    std::vector<double> vertex_size(index.size());
    // Vertex sizes: the minimum over the adjacent cells (gmsh interpolates
    // them linearly); the predicted count integrates 1/h^2 over the old
    // cells: a cell of size h covers sqrt(3)/4 h^2.
    auto sizes_and_count = [&](double theta)
    {
      std::fill(vertex_size.begin(), vertex_size.end(),
                std::numeric_limits<double>::infinity());
      for (std::size_t k = 0; k < n; ++k)
      {
        const double hk = new_size(k, theta);
        for (int v = 0; v < 3; ++v)
          vertex_size[cell_vertices[3 * k + v]]
              = std::min(vertex_size[cell_vertices[3 * k + v]], hk);
      }
      double cells = 0;
      for (std::size_t k = 0; k < n; ++k)
      {
        double inv = 0;
        for (int v = 0; v < 3; ++v)
        {
          const double hv = vertex_size[cell_vertices[3 * k + v]];
          inv += 1 / (3 * hv * hv);
        }
        cells += h[k] * h[k] * inv; // area * 4/sqrt(3) * mean(1/h^2)
      }
      return cells;
    };
    // The predicted count falls monotonically with theta: bisect in log.
    const double top = std::log(std::max(eta_max, 1e-300));
    double lo = top - 200, hi = top + 50;
    for (int it = 0; it < 80; ++it)
    {
      const double mid = 0.5 * (lo + hi);
      (sizes_and_count(std::exp(mid)) > double(target_cells) ? lo : hi) = mid;
    }
    const double theta = std::exp(0.5 * (lo + hi));
    const double predicted = sizes_and_count(theta);

    double pipe_size = std::numeric_limits<double>::infinity();
    triangles->reserve(12 * n);
    for (std::size_t k = 0; k < n; ++k)
    {
      const double* row = all.data() + stride * k;
      for (int v = 0; v < 3; ++v)
        triangles->push_back(row[3 + 2 * v]);
      for (int v = 0; v < 3; ++v)
        triangles->push_back(row[4 + 2 * v]);
      for (int v = 0; v < 3; ++v)
        triangles->push_back(0.0);
      for (int v = 0; v < 3; ++v)
      {
        const double hv = vertex_size[cell_vertices[3 * k + v]];
        triangles->push_back(hv);
        const double d = std::hypot(row[3 + 2 * v] - centre[0], row[4 + 2 * v] - centre[1]);
        if (std::abs(d - radius) <= 1e-6 * radius)
          pipe_size = std::min(pipe_size, hv);
      }
    }
    header[0] = pipe_size;
    header[1] = predicted;
    header[2] = eta_sum;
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
  if (!(intermediate_rtol > 0 and intermediate_rtol < 1))
    fail("intermediate_rtol must lie in (0, 1)");
  if (!(sizes.exponent >= 0.5 and sizes.exponent <= 8))
    fail("exponent must lie in [0.5, 8]");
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
MeshLevel solve_on(const meshing::Domain& domain, const BinghamStokes& from,
                   const FlowParameters& flow, const CaseSetup& setup,
                   std::unique_ptr<BinghamStokes>& solver)
{
  MeshLevel level;
  solver = std::make_unique<BinghamStokes>(domain, flow);
  setup(*solver);
  const auto t0 = clock::now();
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
                              const std::function<void(const MeshLevel&)>& on_level)
{
  seq.validate();
  SequencedSolve result;
  FlowParameters loose = flow;
  loose.newton_rtol = std::max(flow.newton_rtol, seq.intermediate_rtol);
  auto cells_of = [](const meshing::Domain& d)
  {
    std::int64_t n = d.mesh->topology().index_map(2)->size_local();
    MPI_Allreduce(MPI_IN_PLACE, &n, 1, MPI_INT64_T, MPI_SUM, d.mesh->comm());
    return n;
  };
  // One level: mesh (unless given), initial guess from the last level, solve.
  std::unique_ptr<BinghamStokes> previous;
  auto run_level = [&](const meshing::Domain& domain, double mesh_seconds,
                       const std::string& kind, bool last)
  {
    std::unique_ptr<BinghamStokes> solver;
    MeshLevel level;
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
      const auto t0 = clock::now();
      meshing::Domain d = build(std::ldexp(1.0, k), nullptr);
      run_level(d, seconds_since(t0), "coarse", false);
    }
    run_level(start, 0.0, "coarse", true);
    result.domain = start;
  }
  else
  {
    run_level(start, 0.0, "adapted", false);
    meshing::Domain domain = start;
    const std::int64_t n0 = result.levels.back().unknowns;
    const std::int64_t c0 = result.levels.back().cells;
    double overshoot = 1;
    for (int cycle = 1; cycle <= seq.adapt_cycles; ++cycle)
    {
      const auto t0 = clock::now();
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
      const double unknowns_per_cell = double(n0) / double(c0);
      const double target_unknowns = n0 * std::pow(growth, std::min(cycle, growing));
      // gmsh makes more or fewer cells than the size map predicts; the
      // ratio seen on the last cycle corrects the next request.
      const auto target_cells = std::max<std::int64_t>(
          8, std::llround(target_unknowns / unknowns_per_cell / overshoot));
      SizeMap map = size_map(*domain.mesh, eta, target_cells, domain.pipe_centre,
                             domain.pipe_radius, seq.sizes);
      domain = build(1.0, &map);
      overshoot = double(cells_of(domain)) / double(std::max<std::int64_t>(map.predicted_cells, 1));
      run_level(domain, seconds_since(t0), "adapted", cycle == seq.adapt_cycles);
    }
    result.domain = domain;
  }
  result.converged = result.levels.back().stats.converged;
  result.flow = std::move(previous);
  return result;
}

} // namespace liquepipe
