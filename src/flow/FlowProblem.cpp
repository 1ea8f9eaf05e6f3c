#include "flow/FlowProblem.h"

#include "ale/StateTransfer.h"
#include "common/fem_names.h"

#include <algorithm>
#include <cassert>
#include <limits>
#include <stdexcept>

#include <basix/finite-element.h>
#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/Constant.h>
#include <dolfinx/fem/DirichletBC.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/fem/utils.h>
#include <dolfinx/mesh/Mesh.h>
#include <dolfinx/mesh/MeshTags.h>

namespace liquepipe
{

BlockTransfer::BlockTransfer(MPI_Comm comm, const dolfinx::mesh::Mesh& source)
    : _comm(comm), _source(source)
{
}

BlockTransfer::~BlockTransfer() = default;

void BlockTransfer::operator()(std::span<double> x, std::shared_ptr<FunctionSpace> block,
                               const Function<T>& source, int component)
{
  auto [V, map] = block->collapse();
  std::vector<double> coords = V.tabulate_dof_coordinates(false);
  // The evaluator is collective: decide on every rank alike.
  int same = _evaluator and coords == _coords;
  MPI_Allreduce(MPI_IN_PLACE, &same, 1, MPI_INT, MPI_MIN, _comm);
  if (!same)
  {
    _evaluator = std::make_unique<PointEvaluator>(_source, coords);
    _coords = std::move(coords);
  }
  const std::vector<double> values = _evaluator->evaluate(source);
  const int vs = source.function_space()->element()->value_size();
  for (std::size_t k = 0; k < map.size(); ++k)
    x[map[k]] = values[vs * k + component];
}

FlowProblem::FlowProblem(const meshing::Domain& domain,
                         std::shared_ptr<FunctionSpace> W_,
                         std::shared_ptr<FunctionSpace> S_,
                         const FlowParameters& parameters_)
    : parameters(parameters_), comm(domain.mesh->comm()), mesh(domain.mesh),
      facet_tags(domain.facet_tags), W(std::move(W_)), S(std::move(S_)),
      pipe_diameter(2 * domain.pipe_radius)
{
  if (mesh->geometry().cmap().degree() != 2)
    throw std::invalid_argument(
        "the flow solvers need a mesh with curved (order 2) geometry");
  {
    auto [V0, map] = W->sub({0})->collapse();
    V = std::make_shared<FunctionSpace>(std::move(V0));
    _velocity_entries = std::move(map);
    auto [P0, pmap] = W->sub({1})->collapse();
    _P1 = std::make_shared<FunctionSpace>(std::move(P0));
    _pressure_entries = std::move(pmap);
  }
  Q2 = std::make_shared<FunctionSpace>(dolfinx::fem::create_functionspace(
      mesh,
      basix::create_element(basix::element::family::P,
                            basix::cell::type::triangle, 2,
                            basix::element::lagrange_variant::gll_warped, false),
      1));
  DG0 = std::make_shared<FunctionSpace>(dolfinx::fem::create_functionspace(
      mesh,
      basix::create_element(basix::element::family::P,
                            basix::cell::type::triangle, 0,
                            basix::element::lagrange_variant::unset, true),
      1));
  viscosity = std::make_shared<Function<T>>(S);
  viscosity->name = "eta";
  yield_stress = std::make_shared<Function<T>>(S);
  yield_stress->name = "tau_y";
  pipe_velocity = std::make_shared<Function<T>>(V);
  auto tdim = mesh->topology().dim();
  mesh->topology_mutable().create_connectivity(tdim - 1, tdim);

  // Boundary conditions by facet tag.
  using meshing::BoundaryTag;
  auto facets = [&](int tag) { return facet_tags->find(tag); };
  auto W0 = W->sub({0});
  auto zero_velocity = std::make_shared<Function<T>>(V);
  auto count = [&](int tag)
  {
    std::int64_t n = facets(tag).size(), total = 0;
    MPI_Allreduce(&n, &total, 1, MPI_INT64_T, MPI_SUM, comm);
    return total;
  };
  std::vector<std::int32_t> wall_facets;
  for (int tag : {BoundaryTag::bottom, BoundaryTag::side_wall,
                  BoundaryTag::outer_wall})
  {
    auto f = facets(tag);
    wall_facets.insert(wall_facets.end(), f.begin(), f.end());
  }
  std::sort(wall_facets.begin(), wall_facets.end());
  auto wall_dofs = dolfinx::fem::locate_dofs_topological(
      {*W0, *V}, tdim - 1, std::span<const std::int32_t>(wall_facets));
  bcs.push_back(std::make_shared<const dolfinx::fem::DirichletBC<T>>(
      zero_velocity, std::move(wall_dofs), W0));

  auto pipe_facets = facets(BoundaryTag::pipe);
  auto pipe_bc_dofs = dolfinx::fem::locate_dofs_topological(
      {*W0, *V}, tdim - 1, std::span<const std::int32_t>(pipe_facets));
  bcs.push_back(std::make_shared<const dolfinx::fem::DirichletBC<T>>(
      pipe_velocity, std::move(pipe_bc_dofs), W0));

  const std::int32_t n_owned = W->dofmap()->index_map->size_local();
  for (int i = 0; i < 2; ++i)
  {
    auto Wi = W->sub({0})->sub({i});
    auto dofs = dolfinx::fem::locate_dofs_topological(
        *Wi, tdim - 1, std::span<const std::int32_t>(pipe_facets));
    pipe_dofs_local[i] = dofs;
    for (auto d : dofs)
      if (d < n_owned)
        pipe_dofs[i].push_back(d);
  }

  // A velocity component held at 0 on the facets of a tag.
  auto hold = [&](int component, int tag)
  {
    auto Wc = W->sub({0})->sub({component});
    auto f = facets(tag);
    auto dofs
        = dolfinx::fem::locate_dofs_topological(*Wc, tdim - 1, std::span<const std::int32_t>(f));
    bcs.push_back(std::make_shared<const dolfinx::fem::DirichletBC<T>>(
        std::make_shared<const Constant<T>>(0.0), dofs, Wc));
  };
  // The symmetry line of a half tank: u_x = 0.
  half = count(BoundaryTag::symmetry) > 0;
  if (half)
    hold(0, BoundaryTag::symmetry);
  // A rigid lid: the surface stays flat (u_y = 0) and shear-free.
  const bool lid = parameters.surface == SurfaceCondition::rigid_lid
                   and count(BoundaryTag::free_surface) > 0;
  if (lid)
    hold(1, BoundaryTag::free_surface);

  if (count(BoundaryTag::free_surface) == 0 or lid)
    pin_pressure(lid);
  index_dofs();
}

/// Without a traction-free surface the pressure is defined up to a constant:
/// fix it at one point of the surface (p = 0 there, as on a traction-free
/// one; the hydrostatic datum is unchanged) or of the outer boundary: the dof
/// with the smallest global index (the same on every partition).
void FlowProblem::pin_pressure(bool lid)
{
  auto W1 = W->sub({1});
  auto [Q, map] = W1->collapse();
  using meshing::BoundaryTag;
  const int tdim = mesh->topology().dim();
  auto facets = [&](int tag) { return facet_tags->find(tag); };
  std::int64_t n_outer = facets(BoundaryTag::outer_wall).size(), outer = 0;
  MPI_Allreduce(&n_outer, &outer, 1, MPI_INT64_T, MPI_SUM, comm);
  auto f = facets(lid ? BoundaryTag::free_surface : BoundaryTag::outer_wall);
  if (!lid and outer == 0)
    f = facets(BoundaryTag::side_wall);
  auto Qs = std::make_shared<FunctionSpace>(std::move(Q));
  auto dofs = dolfinx::fem::locate_dofs_topological(
      {*W1, *Qs}, tdim - 1, std::span<const std::int32_t>(f));
  // Keep the dof with the smallest global index (same on every partition).
  std::int64_t best = std::numeric_limits<std::int64_t>::max();
  auto imap = W1->dofmap()->index_map;
  std::vector<std::int64_t> global(dofs[0].size());
  imap->local_to_global(std::span<const std::int32_t>(dofs[0]), global);
  for (std::size_t k = 0; k < dofs[0].size(); ++k)
    if (dofs[0][k] < imap->size_local())
      best = std::min(best, global[k]);
  std::int64_t best_all;
  MPI_Allreduce(&best, &best_all, 1, MPI_INT64_T, MPI_MIN, comm);
  std::array<std::vector<std::int32_t>, 2> pin;
  for (std::size_t k = 0; k < dofs[0].size(); ++k)
    if (global[k] == best_all)
    {
      pin[0].push_back(dofs[0][k]);
      pin[1].push_back(dofs[1][k]);
    }
  auto zero_pressure = std::make_shared<Function<T>>(Qs);
  bcs.push_back(
      std::make_shared<const dolfinx::fem::DirichletBC<T>>(zero_pressure,
                                                           std::move(pin), W1));
  }

/// The Dirichlet dofs (bc_dofs, is_bc) and the owned dofs of the velocity
/// and pressure blocks (the convergence checks).
void FlowProblem::index_dofs()
{
  auto W0 = W->sub({0});
  is_bc.assign(W->dofmap()->index_map->size_local()
                  + W->dofmap()->index_map->num_ghosts(),
              0);
  for (auto& bc : bcs)
  {
  auto [dofs, n] = bc->dof_indices();
  bc_dofs.insert(bc_dofs.end(), dofs.begin(), dofs.end());
  for (auto d : dofs)
    is_bc[d] = 1;
  }

  const std::int32_t n_owned_W = W->dofmap()->index_map->size_local();
  {
  auto [V0, map0] = W0->collapse();
  for (auto d : map0)
    if (d < n_owned_W)
      velocity_dofs.push_back(d);
  auto [Q0, map1] = W->sub({1})->collapse();
  for (auto d : map1)
    if (d < n_owned_W)
      pressure_dofs.push_back(d);
  }
}

void FlowProblem::set_uniform_rheology(double eta, double tau_y)
{
  if (!(eta > 0))
    throw std::invalid_argument("viscosity must be > 0 Pa s");
  if (!(tau_y >= 0))
    throw std::invalid_argument("yield stress must be >= 0 Pa");
  std::fill(viscosity->x()->mutable_array().begin(),
            viscosity->x()->mutable_array().end(), eta);
  std::fill(yield_stress->x()->mutable_array().begin(),
            yield_stress->x()->mutable_array().end(), tau_y);
}

void FlowProblem::set_pipe_velocity(std::array<double, 2> U)
{
  // A uniform field: its Lagrange interpolant is U at every node (the same
  // values as interpolate(), without evaluating it at the dof coordinates:
  // every line-search trial sets U).
  assert(V->dofmap()->index_map_bs() == 2);
  std::span<T> v = pipe_velocity->x()->mutable_array();
  for (std::size_t i = 0; i + 1 < v.size(); i += 2)
    v[i] = U[0], v[i + 1] = U[1];
}

std::array<double, 2> FlowProblem::full_pipe(std::array<double, 2> local) const
{
  double global[2];
  MPI_Allreduce(local.data(), global, 2, MPI_DOUBLE, MPI_SUM, comm);
  const double mirror = half ? 2.0 : 1.0;
  return {half ? 0.0 : global[0], mirror * global[1]};
}

std::array<double, 2> FlowProblem::reaction(std::span<const double> res) const
{
  std::array<double, 2> local = {0, 0};
  for (int i = 0; i < 2; ++i)
    for (auto d : pipe_dofs[i])
      local[i] -= res[d];
  return full_pipe(local);
}

void FlowProblem::set_hydrostatic(std::span<double> x, double surface) const
{
  std::fill(x.begin(), x.end(), 0.0);
  auto [Q, map] = W->sub({1})->collapse();
  const std::vector<double> xq = Q.tabulate_dof_coordinates(false);
  for (std::size_t k = 0; k < map.size(); ++k)
    x[map[k]] = -parameters.density * parameters.gravity[1] * (surface - xq[3 * k + 1]);
}

void FlowProblem::rigid_mode(int i, std::span<double> g) const
{
  std::fill(g.begin(), g.end(), 0.0);
  for (auto d : pipe_dofs_local[i])
    g[d] = 1.0;
}

double FlowProblem::max_of(const Function<T>& f) const
{
  double m = 0;
  for (double v : f.x()->array())
    m = std::max(m, v);
  MPI_Allreduce(MPI_IN_PLACE, &m, 1, MPI_DOUBLE, MPI_MAX, comm);
  return m;
}

std::vector<std::shared_ptr<const Function<T>>>
FlowProblem::velocity_pressure_output(const Function<T>& w) const
{
  // As w.sub(i).collapse(), with the entry maps kept from the constructor
  // (collapsing rebuilds the dofmap every time).
  assert(w.function_space() == W);
  std::span<const T> x = w.x()->array();
  auto u = std::make_shared<Function<T>>(V);
  std::span<T> ux = u->x()->mutable_array();
  for (std::size_t i = 0; i < _velocity_entries.size(); ++i)
    ux[i] = x[_velocity_entries[i]];
  u->name = "velocity";
  Function<T> p1(_P1);
  std::span<T> px = p1.x()->mutable_array();
  for (std::size_t i = 0; i < _pressure_entries.size(); ++i)
    px[i] = x[_pressure_entries[i]];
  auto p = std::make_shared<Function<T>>(Q2);
  p->interpolate(p1);
  p->name = "pressure";
  return {u, p};
}

std::vector<std::shared_ptr<const Function<T>>> FlowProblem::rheology_output() const
{
  auto eta = std::make_shared<Function<T>>(Q2);
  eta->interpolate(*viscosity);
  eta->name = "eta";
  auto tau = std::make_shared<Function<T>>(Q2);
  tau->interpolate(*yield_stress);
  tau->name = "tau_y";
  return {eta, tau};
}

std::vector<std::int64_t> FlowProblem::dof_keys() const
{
  auto imap = W->dofmap()->index_map;
  std::vector<std::int64_t> keys(imap->size_local() + imap->num_ghosts(), -1);
  const auto& xdofs = mesh->geometry().dofmap();
  const auto& nodes = mesh->geometry().input_global_indices();
  std::array<std::shared_ptr<const dolfinx::fem::DofMap>, 3> maps
      = {W->sub({0})->sub({0})->dofmap(), W->sub({0})->sub({1})->dofmap(),
         W->sub({1})->dofmap()};
  const std::int32_t cells = mesh->topology().index_map(2)->size_local()
                             + mesh->topology().index_map(2)->num_ghosts();
  for (std::int32_t c = 0; c < cells; ++c)
  {
    // P2 velocity and P2 geometry share the reference node order; the P1
    // pressure dofs are the first three (vertex) nodes.
    auto x = xdofs.links(c);
    for (int comp = 0; comp < 3; ++comp)
    {
      auto d = maps[comp]->cell_dofs(c);
      for (std::size_t j = 0; j < d.size(); ++j)
        keys[d[j]] = 3 * nodes[x[j]] + comp;
    }
  }
  return keys;
}

void FlowProblem::save_function(io::StateArchive& a, const std::string& name,
                                const Function<T>& w) const
{
  // By gmsh node numbers: a restart may partition the mesh anew.
  const auto keys = dof_keys();
  const std::int32_t n_owned = W->dofmap()->index_map->size_local();
  a.put_distributed(name, w.x()->array().subspan(0, n_owned),
                    std::span(keys).subspan(0, n_owned), 1);
}

void FlowProblem::load_function(const io::StateArchive& a, const std::string& name,
                                Function<T>& w) const
{
  const auto values = a.get_distributed(mesh->comm(), name, dof_keys(), 1);
  std::copy(values.begin(), values.end(), w.x()->mutable_array().begin());
}

std::span<const std::int64_t> FlowProblem::cell_keys() const
{
  return mesh->topology().original_cell_index;
}

std::span<const std::int64_t> FlowProblem::node_keys() const
{
  return mesh->geometry().input_global_indices();
}

//-----------------------------------------------------------------------------
std::map<std::string, std::shared_ptr<const Constant<T>>>
body_force_constants(const FlowParameters& p)
{
  return {{"density", std::make_shared<Constant<T>>(p.density)},
          {"gravity", std::make_shared<Constant<T>>(std::vector<T>{p.gravity[0], p.gravity[1]},
                                                    std::vector<std::size_t>{2})}};
}

} // namespace liquepipe
