// liquepipe — gmsh-generated 2D meshes of a rigid pipe in a fluid domain.
#include "meshing/PipeMeshes.h"
#include "meshing/GmshSession.h"

#include <algorithm>
#include <array>
#include <functional>
#include <map>
#include <cmath>
#include <numbers>
#include <sstream>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <dolfinx/common/MPI.h>
#include <dolfinx/fem/CoordinateElement.h>
#include <dolfinx/graph/AdjacencyList.h>
#include <dolfinx/io/cells.h>
#include <dolfinx/io/xdmf_utils.h>
#include <dolfinx/mesh/Mesh.h>
#include <dolfinx/mesh/MeshTags.h>
#include <dolfinx/mesh/Topology.h>
#include <dolfinx/mesh/cell_types.h>
#include <dolfinx/mesh/utils.h>

#include <gmsh.h>

namespace liquepipe::meshing
{
namespace
{
constexpr double pi = std::numbers::pi;

// gmsh element type numbers (see gmsh's MSH format documentation).
constexpr int gmsh_line2 = 1;
constexpr int gmsh_triangle3 = 2;
constexpr int gmsh_line3 = 8;
constexpr int gmsh_triangle6 = 9;

// Physical tag of the fluid surface; dolfinx only needs the cells, but a
// physical surface keeps gmsh's element set well defined.
constexpr int fluid_surface_tag = 1;

//-----------------------------------------------------------------------------
// Validation helpers: every message names the struct field, its value and
// the allowed range, so that a scene file can be fixed without reading code.
[[noreturn]] void fail(const std::string& msg)
{
  throw std::invalid_argument(msg);
}

std::string num(double v)
{
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

void require_positive(const std::string& name, double v)
{
  if (!std::isfinite(v) or v <= 0)
    fail(name + " = " + num(v) + " is invalid: it must be a finite number > 0 [m]");
}

void require_order(const std::string& name, int order)
{
  if (order != 1 and order != 2)
  {
    fail(name + " = " + std::to_string(order)
         + " is invalid: allowed values are 1 (straight triangles) and 2 "
           "(curved 6-node triangles)");
  }
}

void require_segments(const std::string& name, int n)
{
  // The upper bound keeps the integer edge arithmetic far from overflow
  // and catches unit mistakes long before gmsh would run out of memory.
  constexpr int max_segments = 100000;
  if (n < 8 or n > max_segments)
  {
    fail(name + " = " + std::to_string(n)
         + " is invalid: allowed range is [8, " + std::to_string(max_segments)
         + "] (fewer than 8 edges do not resolve the circle)");
  }
}

/// Element size on the tank's pipe boundary [m].
double tank_pipe_size(const TankGeometry& g)
{
  return pi * g.pipe_diameter / g.pipe_segments;
}

/// Element size on the annulus's inner circle [m].
double annulus_inner_size(const AnnulusGeometry& g)
{
  return 2 * pi * g.inner_radius / g.inner_segments;
}

//-----------------------------------------------------------------------------
/// Mesh data on rank 0 in dolfinx input ordering (empty on other ranks).
/// Cells (vertex node lists into `x`, 2 coordinates per node) cut into
/// `nparts` parts of equal size by recursive coordinate bisection: each
/// range of cells is split across its wider extent at the centroid rank that
/// gives each side its share of the parts. Ties are broken by the cell's
/// index, so the partition is a function of the mesh alone. Returns the part
/// of each cell.
std::vector<std::int32_t> coordinate_bisection(const dolfinx::graph::AdjacencyList<std::int64_t>& cells,
                                               std::span<const double> x, int nparts)
{
  const std::int32_t n = cells.num_nodes();
  std::vector<std::array<double, 2>> c(n, {0.0, 0.0});
  for (std::int32_t k = 0; k < n; ++k)
  {
    auto v = cells.links(k);
    for (auto node : v)
      for (int j = 0; j < 2; ++j)
        c[k][j] += x[2 * node + j] / double(v.size());
  }
  std::vector<std::int32_t> order(n), part(n, 0);
  for (std::int32_t k = 0; k < n; ++k)
    order[k] = k;
  std::function<void(std::int32_t*, std::int32_t*, int, int)> cut
      = [&](std::int32_t* first, std::int32_t* last, int part0, int parts)
  {
    if (parts <= 1 or last - first <= 1)
    {
      for (auto* p = first; p != last; ++p)
        part[*p] = part0;
      return;
    }
    std::array<double, 2> lo = {c[*first][0], c[*first][1]}, hi = lo;
    for (auto* p = first; p != last; ++p)
      for (int j = 0; j < 2; ++j)
      {
        lo[j] = std::min(lo[j], c[*p][j]);
        hi[j] = std::max(hi[j], c[*p][j]);
      }
    const int axis = hi[0] - lo[0] >= hi[1] - lo[1] ? 0 : 1;
    const int left = parts / 2;
    auto* middle = first + std::ptrdiff_t(std::llround(double(last - first) * left / parts));
    std::nth_element(first, middle, last, [&](std::int32_t a, std::int32_t b)
                     { return c[a][axis] < c[b][axis] or (c[a][axis] == c[b][axis] and a < b); });
    cut(first, middle, part0, left);
    cut(middle, last, part0 + left, parts - left);
  };
  cut(order.data(), order.data() + n, 0, nparts);
  return part;
}

/// A cell partitioner for dolfinx's create_mesh when every cell is on one
/// rank (as gmsh's meshes are, on rank 0): that rank cuts them by
/// coordinate_bisection; ranks without cells return nothing. As dolfinx's
/// own partitioners do when asked for ghosts (create_mesh always asks, and
/// builds the shared vertices from them), each cell's list is its owner
/// followed by the other owners of the cells it shares a facet with.
dolfinx::mesh::CellPartitionFunction rcb_partitioner(std::span<const double> x)
{
  return [x](MPI_Comm comm, int nparts, int, const dolfinx::graph::AdjacencyList<std::int64_t>& cells,
             dolfinx::mesh::GhostMode ghost_mode)
  {
    int has = cells.num_nodes() > 0, ranks_with_cells = 0;
    MPI_Allreduce(&has, &ranks_with_cells, 1, MPI_INT, MPI_SUM, comm);
    if (ranks_with_cells > 1)
      throw std::logic_error("rcb_partitioner: cells on more than one rank");
    const std::vector<std::int32_t> part = coordinate_bisection(cells, x, nparts);
    const std::int32_t n = cells.num_nodes();
    // Facet neighbours: triangles sharing an edge (a sorted vertex pair).
    std::map<std::pair<std::int64_t, std::int64_t>, std::vector<std::int32_t>> edge_cells;
    if (ghost_mode != dolfinx::mesh::GhostMode::none and nparts > 1)
      for (std::int32_t k = 0; k < n; ++k)
      {
        auto v = cells.links(k);
        for (std::size_t i = 0; i < v.size(); ++i)
        {
          auto a = v[i], b = v[(i + 1) % v.size()];
          edge_cells[{std::min(a, b), std::max(a, b)}].push_back(k);
        }
      }
    std::vector<std::vector<std::int32_t>> ghosts(n);
    for (const auto& [edge, around] : edge_cells)
      for (auto a : around)
        for (auto b : around)
          if (part[b] != part[a])
            ghosts[a].push_back(part[b]);
    std::vector<std::int32_t> dest, offsets = {0};
    for (std::int32_t k = 0; k < n; ++k)
    {
      dest.push_back(part[k]);
      std::sort(ghosts[k].begin(), ghosts[k].end());
      ghosts[k].erase(std::unique(ghosts[k].begin(), ghosts[k].end()), ghosts[k].end());
      dest.insert(dest.end(), ghosts[k].begin(), ghosts[k].end());
      offsets.push_back(std::int32_t(dest.size()));
    }
    return dolfinx::graph::AdjacencyList<std::int32_t>(std::move(dest), std::move(offsets));
  };
}

struct RawMesh
{
  std::vector<double> x;              // (num_nodes, 2), row-major
  std::vector<std::int64_t> cells;    // (num_cells, nodes_per_cell), dolfinx order
  std::vector<std::int64_t> facets;   // (num_facets, nodes_per_facet), dolfinx order
  std::vector<std::int32_t> facet_values; // BoundaryTag of each facet
};

/// @brief Add circle arcs from angle theta0 to theta1 (either direction)
/// around centre point `c`, split so that each arc is < pi (a requirement
/// of geo::addCircleArc) and carries a transfinite constraint giving
/// exactly `n_edges` equal-angle edges in total.
/// @param[in] first_point Existing point tag at theta0, or -1 to create it
/// @param[in] last_point Existing point tag at theta1, or -1 to create it
/// @return Arc curve tags in order from theta0 to theta1
std::vector<int> add_arcs(int c, double cx, double cy, double r,
                          double theta0, double theta1, int n_edges,
                          int first_point, int last_point)
{
  const double sweep = theta1 - theta0;
  // Pieces of at most a quarter turn (plus rounding of the edge counts)
  // stay well below pi.
  const int pieces = std::max(
      1, static_cast<int>(std::ceil(std::abs(sweep) / (pi / 2) - 1e-12)));
  auto point_at = [&](int edge_index)
  {
    const double t = theta0 + sweep * edge_index / n_edges;
    return gmsh::model::geo::addPoint(cx + r * std::cos(t), cy + r * std::sin(t),
                                      0.0);
  };

  std::vector<int> arcs;
  int start = first_point >= 0 ? first_point : point_at(0);
  for (int k = 0; k < pieces; ++k)
  {
    // Integer split of the edges: piece k covers edges [e0, e1).
    const int e0 = n_edges * k / pieces;
    const int e1 = n_edges * (k + 1) / pieces;
    const int end = (k == pieces - 1 and last_point >= 0) ? last_point
                                                           : point_at(e1);
    const int arc = gmsh::model::geo::addCircleArc(start, c, end);
    gmsh::model::geo::mesh::setTransfiniteCurve(arc, e1 - e0 + 1);
    arcs.push_back(arc);
    start = end;
  }
  return arcs;
}

/// @brief Add a full circle of `n_edges` equal edges around centre point
/// `c`, starting (and closing) at its lowest point so that, for n_edges
/// divisible by 4, nodes sit at the bottom, top and springlines (where
/// contact and forces are of interest).
/// @return Arc curve tags, counter-clockwise
std::vector<int> add_circle(int c, double cx, double cy, double r, int n_edges)
{
  const int p = gmsh::model::geo::addPoint(cx, cy - r, 0.0);
  return add_arcs(c, cx, cy, r, -pi / 2, 3 * pi / 2, n_edges, p, p);
}

/// @brief A gmsh field: `size_min` up to `dist_min` from `curves`, growing
/// linearly with distance to `size_max` at `dist_max`, constant beyond.
/// @return the field's tag
int add_grading(const std::vector<int>& curves, double size_min, double size_max,
                double dist_min, double dist_max, int samples_per_curve)
{
  namespace field = gmsh::model::mesh::field;
  const int dist = field::add("Distance");
  field::setNumbers(dist, "CurvesList",
                    std::vector<double>(curves.begin(), curves.end()));
  // The distance is measured to sample points on the curves: sample finer
  // than the boundary edges so that the field is smooth near the pipe.
  field::setNumber(dist, "NumPointsPerCurve", samples_per_curve);

  const int thr = field::add("Threshold");
  field::setNumber(thr, "InField", dist);
  field::setNumber(thr, "SizeMin", size_min);
  field::setNumber(thr, "SizeMax", size_max);
  field::setNumber(thr, "DistMin", dist_min);
  field::setNumber(thr, "DistMax", dist_max);
  return thr;
}

/// @brief Only the background field decides sizes (the transfinite pipe
/// curves are prescribed separately): no sizes from points, curvature or
/// from boundary extension, which would override the grading.
void sizes_from_background_only()
{
  gmsh::option::setNumber("Mesh.MeshSizeExtendFromBoundary", 0);
  gmsh::option::setNumber("Mesh.MeshSizeFromPoints", 0);
  gmsh::option::setNumber("Mesh.MeshSizeFromCurvature", 0);
}

/// @brief Background size field: `size_min` on `curves`, growing linearly
/// with distance to `size_max` at `dist_max`, constant beyond.
void set_size_field(const std::vector<int>& curves, double size_min,
                    double size_max, double dist_max, int samples_per_curve)
{
  gmsh::model::mesh::field::setAsBackgroundMesh(
      add_grading(curves, size_min, size_max, 0.0, dist_max, samples_per_curve));
  sizes_from_background_only();
}

/// @brief Background size from a size map (adaptive meshing): the minimum
/// of the map (a gmsh list-based view, PostView field) and a grading from
/// the pipe size over a few pipe elements. The grading covers the thin
/// sliver between the exact circle and the old mesh's straight-sided
/// triangles, where the view finds no element (gmsh then returns a huge
/// size), and keeps the first layer of cells on the pipe at the pipe size.
void set_size_map(const std::vector<double>& map, const std::vector<int>& pipe_curves,
                  double h_pipe, double size_max, int samples_per_curve)
{
  namespace field = gmsh::model::mesh::field;
  constexpr std::size_t values_per_triangle = 12;
  if (map.empty() or map.size() % values_per_triangle != 0)
    throw std::runtime_error("size map: expected 12 values per triangle, got "
                             + std::to_string(map.size()) + " values");
  const int view = gmsh::view::add("target_size");
  gmsh::view::addListData(view, "ST", static_cast<int>(map.size() / values_per_triangle),
                          map);
  const int post = field::add("PostView");
  field::setNumber(post, "ViewTag", view);

  const int thr = add_grading(pipe_curves, h_pipe, size_max, 0.5 * h_pipe,
                              4 * h_pipe, samples_per_curve);
  const int min = field::add("Min");
  field::setNumbers(min, "FieldsList", {double(post), double(thr)});
  field::setAsBackgroundMesh(min);
  sizes_from_background_only();
}

/// @brief Generate the 2D mesh of the current gmsh model and convert it to
/// dolfinx input ordering.
RawMesh generate_and_extract(int order)
{
  gmsh::model::mesh::generate(2);
  if (order == 2)
  {
    // High-order nodes on curves are placed on the CAD curve, i.e. on the
    // exact circle.
    gmsh::model::mesh::setOrder(2);
  }

  const int cell_type = order == 1 ? gmsh_triangle3 : gmsh_triangle6;
  const int line_type = order == 1 ? gmsh_line2 : gmsh_line3;
  const int nodes_per_cell = order == 1 ? 3 : 6;
  const int nodes_per_facet = order == 1 ? 2 : 3;

  std::vector<std::size_t> element_tags, cell_nodes;
  gmsh::model::mesh::getElementsByType(cell_type, element_tags, cell_nodes, -1);
  if (cell_nodes.empty())
    throw std::runtime_error("gmsh produced no triangles");

  // All gmsh nodes (this includes e.g. arc centre points that no cell
  // uses; those must not reach dolfinx).
  std::vector<std::size_t> node_tags;
  std::vector<double> coords, param;
  gmsh::model::mesh::getNodes(node_tags, coords, param, -1, -1, false, false);
  const std::size_t max_tag
      = node_tags.empty() ? 0 : *std::max_element(node_tags.begin(), node_tags.end());
  std::vector<std::int64_t> tag_to_pos(max_tag + 1, -1);
  for (std::size_t i = 0; i < node_tags.size(); ++i)
    tag_to_pos[node_tags[i]] = static_cast<std::int64_t>(i);

  // Number the nodes used by cells contiguously (in gmsh tag order); this
  // index is the "input global index" dolfinx uses for cells and facets.
  std::vector<std::int64_t> tag_to_index(max_tag + 1, -1);
  for (std::size_t t : cell_nodes)
  {
    if (t > max_tag or tag_to_pos[t] < 0)
      throw std::runtime_error("gmsh cell refers to an unknown node");
    tag_to_index[t] = 0;
  }
  RawMesh raw;
  std::int64_t num_nodes = 0;
  for (std::size_t t = 0; t <= max_tag; ++t)
  {
    if (tag_to_index[t] < 0)
      continue;
    tag_to_index[t] = num_nodes++;
    const std::size_t p = tag_to_pos[t];
    // gdim = 2: drop z (dolfinx takes the geometric dimension from xshape).
    raw.x.push_back(coords[3 * p]);
    raw.x.push_back(coords[3 * p + 1]);
  }

  std::vector<std::int64_t> cells(cell_nodes.size());
  std::transform(cell_nodes.begin(), cell_nodes.end(), cells.begin(),
                 [&](std::size_t t) { return tag_to_index[t]; });
  raw.cells = dolfinx::io::cells::apply_permutation(
      cells, {cells.size() / nodes_per_cell, std::size_t(nodes_per_cell)},
      dolfinx::io::cells::perm_gmsh(dolfinx::mesh::CellType::triangle,
                                    nodes_per_cell));

  // Boundary line elements with the physical tag of their group.
  std::vector<std::int64_t> facets;
  gmsh::vectorpair groups;
  gmsh::model::getPhysicalGroups(groups, 1);
  for (auto [dim, tag] : groups)
  {
    std::vector<int> entities;
    gmsh::model::getEntitiesForPhysicalGroup(dim, tag, entities);
    for (int e : entities)
    {
      std::vector<std::size_t> line_tags, line_nodes;
      gmsh::model::mesh::getElementsByType(line_type, line_tags, line_nodes, e);
      for (std::size_t t : line_nodes)
      {
        if (t > max_tag or tag_to_index[t] < 0)
          throw std::runtime_error("gmsh boundary line refers to a node of no cell");
        facets.push_back(tag_to_index[t]);
      }
      raw.facet_values.insert(raw.facet_values.end(),
                              line_nodes.size() / nodes_per_facet, tag);
    }
  }
  raw.facets = dolfinx::io::cells::apply_permutation(
      facets, {facets.size() / nodes_per_facet, std::size_t(nodes_per_facet)},
      dolfinx::io::cells::perm_gmsh(dolfinx::mesh::CellType::interval,
                                    nodes_per_facet));
  return raw;
}

/// @brief Run `build_model` (gmsh geometry + size field) on rank 0, mesh,
/// and distribute the result over `comm`.
///
/// gmsh errors on rank 0 are broadcast so that every rank throws instead
/// of the others waiting forever in the collective mesh creation.
template <typename F>
Domain build_domain(MPI_Comm comm, int order, const std::string& name,
                    F build_model, std::array<double, 2> centre, double radius)
{
  const int rank = dolfinx::MPI::rank(comm);
  RawMesh raw;
  std::string error;
  if (rank == 0)
  {
    try
    {
      GmshSession session(name);
      try
      {
        build_model();
        gmsh::model::geo::synchronize();
        raw = generate_and_extract(order);
      }
      catch (const std::exception&)
      {
        throw; // our own checks of gmsh's output
      }
      catch (...)
      {
        // gmsh 4.8 throws std::string (not std::exception) on errors; the
        // logger holds the same message.
        std::string last;
        gmsh::logger::getLastError(last);
        throw std::runtime_error(last.empty() ? "unknown gmsh error" : last);
      }
    }
    catch (const std::exception& e)
    {
      error = e.what();
      raw = RawMesh();
    }
    catch (...)
    {
      error = "unknown gmsh error";
      raw = RawMesh();
    }
  }

  int error_size = static_cast<int>(error.size());
  MPI_Bcast(&error_size, 1, MPI_INT, 0, comm);
  if (error_size > 0)
  {
    error.resize(error_size);
    MPI_Bcast(error.data(), error_size, MPI_CHAR, 0, comm);
    throw std::runtime_error("liquepipe::meshing: gmsh failed to mesh '" + name
                             + "': " + error);
  }

  const int nodes_per_cell = order == 1 ? 3 : 6;
  const std::size_t num_nodes = raw.x.size() / 2;
  const dolfinx::fem::CoordinateElement cmap(dolfinx::mesh::CellType::triangle,
                                             order);
  // The same partition for the same mesh in every process. dolfinx's
  // default, PT-Scotch, partitions the same graph differently from run to
  // run, whatever its seed, and with the partition the order of every
  // parallel sum: results of a 2-rank run differed in the last bits. All
  // cells are on rank 0 here, so rank 0 cuts them by
  // recursive coordinate bisection (rcb_partitioner), a function of the
  // mesh alone.
  auto mesh = std::make_shared<dolfinx::mesh::Mesh>(dolfinx::mesh::create_mesh(
      comm, dolfinx::graph::regular_adjacency_list(std::move(raw.cells),
                                                   nodes_per_cell),
      cmap, raw.x, {num_nodes, 2}, dolfinx::mesh::GhostMode::none,
      rcb_partitioner(raw.x)));

  // Facet entities and facet->cell connectivity: needed by the tags below
  // and by every ds integral.
  const int tdim = mesh->topology().dim();
  mesh->topology_mutable().create_entities(tdim - 1);
  mesh->topology_mutable().create_connectivity(tdim - 1, tdim);

  // Map the facets (in input node indices, all on rank 0) to local vertex
  // lists on the ranks that hold them.
  auto [entities, values] = dolfinx::io::xdmf_utils::distribute_entity_data(
      *mesh, tdim - 1, raw.facets, raw.facet_values);
  auto facet_tags = std::make_shared<dolfinx::mesh::MeshTags<std::int32_t>>(
      dolfinx::mesh::create_meshtags(
          mesh, tdim - 1,
          dolfinx::graph::regular_adjacency_list(std::move(entities), 2),
          std::span<const std::int32_t>(values)));
  facet_tags->name = "facet_tags";

  return Domain{mesh, facet_tags, centre, radius};
}
} // namespace

//-----------------------------------------------------------------------------
namespace
{
double max_cells = default_max_cells;

/// Cells per unit area at element size h (equilateral triangles).
double cells_per_area(double h) { return 4 / (std::sqrt(3.0) * h * h); }

void check_cells(double cells, const std::string& keys)
{
  if (cells > max_cells)
    fail("the mesh would have about " + num(std::round(cells)) + " cells (~"
         + num(std::round(4.5 * cells)) + " unknowns, P2/P1), more than the "
         + num(max_cells) + " cells (~" + num(4.5 * max_cells)
         + " unknowns) a workstation meshes and solves in reasonable time: coarsen "
         + keys + ", or pass --force to mesh it anyway");
}
} // namespace

void set_max_cells(double cells) { max_cells = cells; }

namespace
{
/// The cells of a tank's mesh by the size control that sets them: the
/// rings graded from the pipe, the strips graded from a trench's outline
/// (0 without one) and the rest at far_size.
struct CellEstimate
{
  double pipe = 0, outline = 0, far = 0;
  double total() const { return pipe + outline + far; }
};

/// The trench outline's element size (as build_tank sets it).
double outline_size(const TankGeometry& g)
{
  return g.trench.size > 0 ? g.trench.size : std::max(tank_pipe_size(g), g.far_size / 3);
}

/// Length of the trench's outline inside the meshed tank (its walls and
/// floor; on the half tank one wall and half the floor) [m].
double outline_length(const TankGeometry& g)
{
  const Trench& t = g.trench;
  const double wall = std::hypot(0.5 * (t.top_width - t.bottom_width), t.depth);
  return g.half ? wall + 0.5 * t.bottom_width : 2 * wall + t.bottom_width;
}

CellEstimate estimate_tank_cells(const TankGeometry& g)
{
  CellEstimate e;
  const double R = 0.5 * g.pipe_diameter;
  const double hp = tank_pipe_size(g), hf = std::max(g.far_size, hp);
  const double grading = g.grading_distance > 0 ? g.grading_distance : 2 * g.pipe_diameter;
  // (The half tank meshes the half x >= pipe_x of the tank.)
  const double total = (g.half ? 0.5 : 1.0) * g.width * g.height;
  const double c = 4 / std::sqrt(3.0); // cells per h^2 of area
  // Rings around the pipe (half of each on the half tank) where the size
  // grows as h = hp + s d with the distance d from the pipe, up to the
  // grading distance or until they fill the tank's area; the rest at
  // far_size. Integrated exactly (the rings near a fine pipe dominate).
  const double share = g.half ? std::numbers::pi : 2 * std::numbers::pi;
  const double d_fill = -R + std::sqrt(R * R + 2 * total / share);
  const double d = std::min(grading, d_fill);
  const double s = (hf - hp) / grading;
  const double ring_area = share * (R * d + 0.5 * d * d);
  double near;
  if (s * d < 1e-12 * hp)
    near = c * ring_area / (hp * hp);
  else
  {
    const double u1 = hp + s * d;
    near = share * c / s
           * ((R - hp / s) * (1 / hp - 1 / u1) + std::log(u1 / hp) / s);
  }
  e.pipe = near;
  double graded_area = ring_area;
  if (g.trench.present())
  {
    // Strips on both sides of the outline where the size grows from the
    // outline's size h0 as h0 + s0 x with the distance x, to far_size at
    // the grading distance (build_tank: the smaller of this field and the
    // pipe's). Their cells are counted on top of the pipe's rings (where the
    // two overlap the mesh has fewer: an upper bound there, which a fine
    // outline dominates): 2 L int_0^d c/(h0 + s0 x)^2 dx.
    const double L = outline_length(g);
    const double h0 = std::min(outline_size(g), hf);
    const double d0 = std::min(grading, total / (2 * L));
    const double s0 = (hf - h0) / grading;
    e.outline = s0 * d0 < 1e-12 * h0 ? 2 * L * c * d0 / (h0 * h0)
                                      : 2 * L * c / s0 * (1 / h0 - 1 / (h0 + s0 * d0));
    graded_area += 2 * L * d0;
  }
  e.far = std::max(0.0, total - graded_area) * c / (hf * hf);
  return e;
}
} // namespace

double estimate_cells(const TankGeometry& g)
{
  if (g.size_map)
    return 0;
  return estimate_tank_cells(g).total();
}

double estimate_cells(const AnnulusGeometry& g)
{
  const double h0 = 2 * std::numbers::pi * g.inner_radius / g.inner_segments;
  const double h1 = std::max(g.outer_size, h0);
  double cells = 0;
  const int n = 400;
  for (int k = 0; k < n; ++k)
  {
    const double s = (k + 0.5) / n;
    const double r = g.inner_radius + s * (g.outer_radius - g.inner_radius);
    cells += 2 * std::numbers::pi * r * (g.outer_radius - g.inner_radius) / n
             * cells_per_area(h0 + s * (h1 - h0));
  }
  return cells;
}

std::vector<std::array<double, 2>> Trench::polygon(double surface) const
{
  const double y = surface - depth;
  return {{centre_x - 0.5 * top_width, surface},
          {centre_x - 0.5 * bottom_width, y},
          {centre_x + 0.5 * bottom_width, y},
          {centre_x + 0.5 * top_width, surface}};
}

namespace
{
/// The trench of `g`: its shape, inside the tank, the pipe inside it with a
/// gap of one pipe element `h` (pipe radius r).
void validate_trench(const TankGeometry& g, double r, double h)
{
    const Trench& t = g.trench;
    // A gap of one pipe element between the pipe and the outline, and the
    // outline inside the tank.
    if (!(t.bottom_width > 0 and t.bottom_width <= t.top_width))
      fail("trench.bottom_width = " + num(t.bottom_width) + " must be in (0, top_width = "
           + num(t.top_width) + "] m");
    if (!(t.depth > 0 and t.depth < g.height - h))
      fail("trench.depth = " + num(t.depth) + " must be in (0, " + num(g.height - h)
           + ") m: the trench floor must lie above the tank bottom by one pipe element");
    if (g.half and std::abs(t.centre_x - g.pipe_x) > 1e-12 * g.width)
      fail("trench.centre_x = " + num(t.centre_x) + " must be pipe_x = " + num(g.pipe_x)
           + " on a half tank (the trench is symmetric about the pipe)");
    // (the half tank's symmetry line cuts the trench in two)
    if ((!g.half and t.centre_x - 0.5 * t.top_width < h)
        or t.centre_x + 0.5 * t.top_width > g.width - h)
      fail("trench.top_width = " + num(t.top_width) + " m about x = " + num(t.centre_x)
           + " m leaves the tank [0, " + num(g.width) + "] m (a gap of one pipe element, "
           + num(h) + " m, to the walls)");
    // The pipe inside: its distance to the floor and to the two walls.
    const double y_floor = g.height - t.depth;
    auto wall_distance = [&](double sign)
    {
      // Line through (c + s bw/2, y_floor) and (c + s tw/2, H); distance of the
      // pipe centre, positive inside.
      const double x0 = t.centre_x + sign * 0.5 * t.bottom_width, y0 = y_floor;
      const double x1 = t.centre_x + sign * 0.5 * t.top_width, y1 = g.height;
      const double nx = -(y1 - y0) * sign, ny = (x1 - x0) * sign; // inward normal
      const double n = std::hypot(nx, ny);
      return ((g.pipe_x - x0) * nx + (g.pipe_y - y0) * ny) / n;
    };
    const double floor_gap = g.pipe_y - y_floor - r;
    const double wall_gap = std::min(wall_distance(-1.0), wall_distance(1.0)) - r;
    if (std::min(floor_gap, wall_gap) < h)
      fail(std::string(floor_gap < wall_gap ? "trench.depth" : "trench.bottom_width")
           + ": the pipe (centre (" + num(g.pipe_x) + ", " + num(g.pipe_y) + ") m, D = "
           + num(g.pipe_diameter) + " m) must lie inside the trench with a gap of one pipe "
           "element (" + num(h) + " m) to its floor and walls; the gaps are " + num(floor_gap)
           + " m to the floor, " + num(wall_gap) + " m to the walls");
}
} // namespace

void validate(const TankGeometry& g)
{
  require_positive("TankGeometry.width", g.width);
  require_positive("TankGeometry.height", g.height);
  require_positive("TankGeometry.pipe_diameter", g.pipe_diameter);
  require_positive("TankGeometry.far_size", g.far_size);
  require_segments("TankGeometry.pipe_segments", g.pipe_segments);
  require_order("TankGeometry.order", g.order);
  if (!std::isfinite(g.grading_distance) or g.grading_distance < 0)
  {
    fail("TankGeometry.grading_distance = " + num(g.grading_distance)
         + " is invalid: it must be >= 0 [m] (0 selects 2*pipe_diameter)");
  }
  if (!std::isfinite(g.pipe_x) or !std::isfinite(g.pipe_y))
  {
    fail("TankGeometry pipe centre (pipe_x, pipe_y) = (" + num(g.pipe_x) + ", "
         + num(g.pipe_y) + ") is invalid: it must be finite [m]");
  }

  // The pipe must keep at least one pipe-boundary element between itself
  // and each tank boundary, otherwise gmsh produces degenerate cells (or
  // the hole cuts the boundary).
  const double r = 0.5 * g.pipe_diameter;
  const double h = tank_pipe_size(g);
  const std::string gap = " (the gap must be at least one pipe element, "
                          "pi*pipe_diameter/pipe_segments = "
                          + num(h) + " m)";
  auto check_range = [&](const std::string& field, double v, double lo,
                         double hi, const std::string& walls)
  {
    if (v < lo or v > hi)
    {
      fail("TankGeometry." + field + " = " + num(v)
           + " puts the pipe (diameter " + num(g.pipe_diameter)
           + ") outside or too close to " + walls + ": allowed range is ["
           + num(lo) + ", " + num(hi) + "] m" + gap);
    }
  };
  const double x_lo = r + h, x_hi = g.width - r - h;
  const double y_lo = r + h, y_hi = g.height - r - h;
  if (x_lo > x_hi)
  {
    fail("TankGeometry.width = " + num(g.width) + " is too small for "
         "pipe_diameter = " + num(g.pipe_diameter) + ": need width >= "
         + num(2 * (r + h)) + " m" + gap);
  }
  if (y_lo > y_hi)
  {
    fail("TankGeometry.height = " + num(g.height) + " is too small for "
         "pipe_diameter = " + num(g.pipe_diameter) + ": need height >= "
         + num(2 * (r + h)) + " m" + gap);
  }
  // For the half tank the line x = pipe_x is a symmetry line, not a wall,
  // but the pipe must still lie inside the tank 0 <= x <= width.
  check_range("pipe_x", g.pipe_x, x_lo, x_hi,
              "the side walls x = 0 and x = width = " + num(g.width));
  check_range("pipe_y", g.pipe_y, y_lo, y_hi,
              "the bottom y = 0 and the free surface y = height = "
                  + num(g.height));
  // Bounds from what can be meshed and solved on a workstation.
  for (auto [field, v] : {std::pair{"width", g.width}, std::pair{"height", g.height}})
    if (v > 1000 * g.pipe_diameter)
      fail(std::string("TankGeometry.") + field + " = " + num(v)
           + " is more than 1000 pipe diameters (" + num(1000 * g.pipe_diameter)
           + " m): the flow around a pipe needs a tank of a few tens of diameters");
  const double extent = std::max(g.width, g.height);
  if (g.far_size > extent)
    fail("TankGeometry.far_size = " + num(g.far_size)
         + " is larger than the tank (max(width, height) = " + num(extent)
         + " m): it must be <= " + num(extent) + " m");
  const double diagonal = std::hypot(g.width, g.height);
  if (g.grading_distance > diagonal)
    fail("TankGeometry.grading_distance = " + num(g.grading_distance)
         + " is larger than the tank's diagonal (" + num(diagonal)
         + " m): it must be <= " + num(diagonal) + " m (0 selects 2*pipe_diameter)");
  if (g.trench.present())
    validate_trench(g, r, h);
  if (g.size_map)
    return; // (an adaptive mesh's count is bounded by its sequence)
  // The bound names the size control that sets most of the cells first: the
  // trench's outline (trench.size) or the pipe and far field.
  const CellEstimate e = estimate_tank_cells(g);
  const std::string tank_keys = "TankGeometry.far_size = " + num(g.far_size)
                                + ", TankGeometry.pipe_segments = " + num(g.pipe_segments)
                                + " or TankGeometry.grading_distance = "
                                + num(g.grading_distance);
  if (g.trench.present() and e.outline >= e.pipe and e.total() > max_cells)
  {
    // The finest outline size within the bound, by bisection (the estimate
    // falls as the size grows), when far_size itself is within it.
    TankGeometry coarse = g;
    coarse.trench.size = g.far_size;
    std::string within;
    if (estimate_tank_cells(coarse).total() <= max_cells)
    {
      double lo = outline_size(g), hi = g.far_size;
      for (int k = 0; k < 60 and hi > lo * (1 + 1e-3); ++k)
      {
        coarse.trench.size = std::sqrt(lo * hi);
        (estimate_tank_cells(coarse).total() > max_cells ? lo : hi) = coarse.trench.size;
      }
      within = "; trench.size >= " + num(hi) + " m is within the bound";
    }
    check_cells(e.total(), "trench.size = " + num(outline_size(g))
                               + " m (the trench outline's element size, "
                               + (g.trench.size > 0 ? "given" : "the default max(pipe element, "
                                                                "far_size/3)")
                               + ": about " + num(std::round(e.outline))
                               + " cells graded from the outline" + within + "), or "
                               + tank_keys);
  }
  else
    check_cells(e.total(), tank_keys
                               + (g.trench.present() ? " (or trench.size = "
                                                           + num(outline_size(g)) + " m)"
                                                     : std::string()));
}

//-----------------------------------------------------------------------------
void validate(const AnnulusGeometry& g)
{
  require_positive("AnnulusGeometry.inner_radius", g.inner_radius);
  require_positive("AnnulusGeometry.outer_radius", g.outer_radius);
  require_positive("AnnulusGeometry.outer_size", g.outer_size);
  require_segments("AnnulusGeometry.inner_segments", g.inner_segments);
  require_order("AnnulusGeometry.order", g.order);
  const double h = annulus_inner_size(g);
  if (g.outer_radius < g.inner_radius + h)
  {
    fail("AnnulusGeometry.outer_radius = " + num(g.outer_radius)
         + " is invalid: it must be >= inner_radius + 2*pi*inner_radius/"
           "inner_segments = "
         + num(g.inner_radius + h)
         + " m (the gap must hold at least one pipe element)");
  }
  if (g.outer_radius > 1000 * g.inner_radius)
    fail("AnnulusGeometry.outer_radius = " + num(g.outer_radius)
         + " is more than 1000 pipe radii (" + num(1000 * g.inner_radius)
         + " m): the far field of a pipe needs far less (a few tens of diameters)");
  if (g.outer_size > g.outer_radius)
    fail("AnnulusGeometry.outer_size = " + num(g.outer_size)
         + " is larger than the annulus (outer_radius = " + num(g.outer_radius)
         + " m): it must be <= outer_radius");
  check_cells(estimate_cells(g), "AnnulusGeometry.outer_size = " + num(g.outer_size)
                                     + " or AnnulusGeometry.inner_segments = "
                                     + num(g.inner_segments));
}

//-----------------------------------------------------------------------------
/// The curves and surfaces of a tank model, by role.
struct TankCurves
{
  std::vector<int> pipe_arcs, bottoms, sides, tops, symmetry_lines, surfaces;
  std::vector<int> outline; ///< the trench's outline (interior curves)
};

/// The full tank: the rectangle with the pipe's hole; with a trench its
/// outline splits the surface line and the soil into the trench (with the
/// pipe) and the native soil around it.
TankCurves full_tank_curves(const TankGeometry& g, int pipe_segments)
{
  namespace geo = gmsh::model::geo;
  const double W = g.width, H = g.height, px = g.pipe_x, py = g.pipe_y;
  const double r = 0.5 * g.pipe_diameter;
  const int c = geo::addPoint(px, py, 0.0);
  TankCurves t;
  auto& [pipe_arcs, bottoms, sides, tops, symmetry_lines, surfaces, outline] = t;
  const int p00 = geo::addPoint(0, 0, 0), p10 = geo::addPoint(W, 0, 0);
  const int p11 = geo::addPoint(W, H, 0), p01 = geo::addPoint(0, H, 0);
  bottoms = {geo::addLine(p00, p10)};
  sides = {geo::addLine(p10, p11), geo::addLine(p01, p00)};
  pipe_arcs = add_circle(c, px, py, r, pipe_segments);
  const int hole_loop = geo::addCurveLoop(pipe_arcs);
  if (!g.trench.present())
  {
    tops = {geo::addLine(p11, p01)};
    const int outer = geo::addCurveLoop({bottoms[0], sides[0], tops[0], sides[1]});
    surfaces = {geo::addPlaneSurface({outer, hole_loop})};
  }
  else
  {
    const auto corner = g.trench.polygon(H);
    const int A = geo::addPoint(corner[0][0], corner[0][1], 0);
    const int B = geo::addPoint(corner[1][0], corner[1][1], 0);
    const int C = geo::addPoint(corner[2][0], corner[2][1], 0);
    const int D = geo::addPoint(corner[3][0], corner[3][1], 0);
    const int top_right = geo::addLine(p11, D), top_mid = geo::addLine(D, A),
              top_left = geo::addLine(A, p01);
    tops = {top_right, top_mid, top_left};
    const int AB = geo::addLine(A, B), BC = geo::addLine(B, C), CD = geo::addLine(C, D);
    outline = {AB, BC, CD};
    const int native = geo::addCurveLoop(
        {bottoms[0], sides[0], top_right, -CD, -BC, -AB, top_left, sides[1]});
    const int trench = geo::addCurveLoop({AB, BC, CD, top_mid});
    surfaces = {geo::addPlaneSurface({native}), geo::addPlaneSurface({trench, hole_loop})};
  }
  return t;
}

/// The half tank x >= pipe_x: one loop running bottom -> side wall -> free
/// surface -> upper symmetry line -> half circle (top to bottom, clockwise)
/// -> lower symmetry line; a half trench's floor meets the symmetry line
/// below the pipe.
TankCurves half_tank_curves(const TankGeometry& g)
{
  namespace geo = gmsh::model::geo;
  const double W = g.width, H = g.height, px = g.pipe_x, py = g.pipe_y;
  const double r = 0.5 * g.pipe_diameter;
  const int c = geo::addPoint(px, py, 0.0);
  TankCurves t;
  auto& [pipe_arcs, bottoms, sides, tops, symmetry_lines, surfaces, outline] = t;
  const int a = geo::addPoint(px, 0, 0), b = geo::addPoint(W, 0, 0);
  const int cc = geo::addPoint(W, H, 0), d = geo::addPoint(px, H, 0);
  const int e = geo::addPoint(px, py + r, 0), f = geo::addPoint(px, py - r, 0);
  bottoms = {geo::addLine(a, b)};
  sides = {geo::addLine(b, cc)};
  const int sym_top = geo::addLine(d, e);
  const int n_half = (g.pipe_segments + 1) / 2;
  pipe_arcs = add_arcs(c, px, py, r, pi / 2, -pi / 2, n_half, e, f);
  if (!g.trench.present())
  {
    tops = {geo::addLine(cc, d)};
    const int sym_bottom = geo::addLine(f, a);
    symmetry_lines = {sym_top, sym_bottom};
    std::vector<int> loop = {bottoms[0], sides[0], tops[0], sym_top};
    loop.insert(loop.end(), pipe_arcs.begin(), pipe_arcs.end());
    loop.push_back(sym_bottom);
    surfaces = {geo::addPlaneSurface({geo::addCurveLoop(loop)})};
  }
  else
  {
    // The half trench: its floor meets the symmetry line below the pipe.
    const auto corner = g.trench.polygon(H);
    const int C = geo::addPoint(corner[2][0], corner[2][1], 0);
    const int D = geo::addPoint(corner[3][0], corner[3][1], 0);
    const int Bs = geo::addPoint(px, corner[2][1], 0);
    const int top_right = geo::addLine(cc, D), top_mid = geo::addLine(D, d);
    tops = {top_right, top_mid};
    const int sym_mid = geo::addLine(f, Bs), sym_bottom = geo::addLine(Bs, a);
    symmetry_lines = {sym_top, sym_mid, sym_bottom};
    const int wall = geo::addLine(D, C), floor = geo::addLine(C, Bs);
    outline = {wall, floor};
    const int native
        = geo::addCurveLoop({bottoms[0], sides[0], top_right, wall, floor, sym_bottom});
    std::vector<int> loop = {top_mid, sym_top};
    loop.insert(loop.end(), pipe_arcs.begin(), pipe_arcs.end());
    loop.insert(loop.end(), {sym_mid, -floor, -wall});
    surfaces = {geo::addPlaneSurface({native}), geo::addPlaneSurface({geo::addCurveLoop(loop)})};
  }
  return t;
}

Domain build_tank(MPI_Comm comm, const TankGeometry& g)
{
  // Every rank validates (cheap, deterministic), so all ranks throw the
  // same std::invalid_argument before any collective call.
  validate(g);
  const double r = 0.5 * g.pipe_diameter;
  const bool mapped = g.size_map != nullptr;
  if (mapped and g.half)
    fail("TankGeometry.size_map: adaptive meshes of the half tank are not supported");
  // With a size map the pipe edge count follows the map's size on the pipe.
  const int pipe_segments
      = mapped and g.pipe_boundary_size > 0
            ? std::clamp(static_cast<int>(std::ceil(pi * g.pipe_diameter
                                                    / g.pipe_boundary_size)),
                         8, 100000)
            : g.pipe_segments;
  const double h_pipe = pi * g.pipe_diameter / pipe_segments;
  const double grading
      = g.grading_distance > 0 ? g.grading_distance : 2 * g.pipe_diameter;

  auto build_model = [&]()
  {
    namespace geo = gmsh::model::geo;
    const TankCurves t = g.half ? half_tank_curves(g) : full_tank_curves(g, pipe_segments);
    const auto& [pipe_arcs, bottoms, sides, tops, symmetry_lines, surfaces, outline] = t;
    geo::synchronize();

    gmsh::model::addPhysicalGroup(2, surfaces, fluid_surface_tag);
    gmsh::model::setPhysicalName(2, fluid_surface_tag, "fluid");
    auto group = [](const std::vector<int>& curves, BoundaryTag tag,
                    const std::string& label)
    {
      if (curves.empty())
        return;
      gmsh::model::addPhysicalGroup(1, curves, tag);
      gmsh::model::setPhysicalName(1, tag, label);
    };
    group(bottoms, BoundaryTag::bottom, "bottom");
    group(sides, BoundaryTag::side_wall, "side_wall");
    group(tops, BoundaryTag::free_surface, "free_surface");
    group(pipe_arcs, BoundaryTag::pipe, "pipe");
    group(symmetry_lines, BoundaryTag::symmetry, "symmetry");

    const int edges_per_arc = pipe_segments / 4 + 1;
    if (mapped)
      set_size_map(*g.size_map, pipe_arcs, h_pipe, g.far_size, 8 * edges_per_arc);
    else if (!outline.empty())
    {
      // Graded from the pipe and from the trench's outline, the smaller.
      namespace field = gmsh::model::mesh::field;
      const double h_outline
          = g.trench.size > 0 ? g.trench.size : std::max(h_pipe, g.far_size / 3);
      const int a = add_grading(pipe_arcs, h_pipe, g.far_size, 0.0, grading, 8 * edges_per_arc);
      const int b = add_grading(outline, h_outline, g.far_size, 0.0, grading, 200);
      const int m = field::add("Min");
      field::setNumbers(m, "FieldsList", {double(a), double(b)});
      field::setAsBackgroundMesh(m);
      sizes_from_background_only();
    }
    else
      set_size_field(pipe_arcs, h_pipe, g.far_size, grading, 8 * edges_per_arc);
    gmsh::option::setNumber("Mesh.MeshSizeMax", std::max(h_pipe, g.far_size));
  };

  return build_domain(comm, g.order, g.half ? "half_tank" : "tank", build_model,
                      {g.pipe_x, g.pipe_y}, r);
}

//-----------------------------------------------------------------------------
Domain build_annulus(MPI_Comm comm, const AnnulusGeometry& g)
{
  validate(g);
  const double a = g.inner_radius, b = g.outer_radius;
  const double h_inner = annulus_inner_size(g);

  auto build_model = [&]()
  {
    namespace geo = gmsh::model::geo;
    const int c = geo::addPoint(0, 0, 0);
    const std::vector<int> inner = add_circle(c, 0, 0, a, g.inner_segments);

    // The outer wall is sized by the field (about outer_size), but a
    // transfinite count keeps its edges of equal angle, which makes the
    // polygonal (order 1) area predictable.
    const int n_outer = std::max(
        8, static_cast<int>(std::ceil(2 * pi * b / g.outer_size - 1e-9)));
    const std::vector<int> outer = add_circle(c, 0, 0, b, n_outer);
    const int surface = geo::addPlaneSurface(
        {geo::addCurveLoop(outer), geo::addCurveLoop(inner)});
    geo::synchronize();

    gmsh::model::addPhysicalGroup(2, {surface}, fluid_surface_tag);
    gmsh::model::setPhysicalName(2, fluid_surface_tag, "fluid");
    gmsh::model::addPhysicalGroup(1, inner, BoundaryTag::pipe);
    gmsh::model::setPhysicalName(1, BoundaryTag::pipe, "pipe");
    gmsh::model::addPhysicalGroup(1, outer, BoundaryTag::outer_wall);
    gmsh::model::setPhysicalName(1, BoundaryTag::outer_wall, "outer_wall");

    const int edges_per_arc = g.inner_segments / 4 + 1;
    set_size_field(inner, h_inner, g.outer_size, b - a, 8 * edges_per_arc);
    gmsh::option::setNumber("Mesh.MeshSizeMax", std::max(h_inner, g.outer_size));
  };

  return build_domain(comm, g.order, "annulus", build_model, {0.0, 0.0}, a);
}

} // namespace liquepipe::meshing
