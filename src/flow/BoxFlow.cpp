// liquepipe — what the 3D flow methods share (flow/BoxFlow.h).
#include "flow/BoxFlow.h"

#include "common/Log.h"
#include "common/fem_names.h"
#include "common/petsc_check.h"
#include "flow/AugmentedLagrangian3D.h"
#include "flow/BinghamStokes3D.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>
#include <stdexcept>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/Constant.h>
#include <dolfinx/fem/DirichletBC.h>
#include <dolfinx/fem/Form.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/fem/assembler.h>
#include <dolfinx/fem/petsc.h>
#include <dolfinx/fem/utils.h>
#include <dolfinx/la/petsc.h>
#include <dolfinx/mesh/Mesh.h>
#include <dolfinx/mesh/MeshTags.h>

namespace liquepipe
{
namespace
{
using BC = dolfinx::fem::DirichletBC<T>;

std::string str(double v)
{
  std::ostringstream s;
  s << v;
  return s.str();
}
} // namespace

void assemble_symmetric(dolfinx::la::petsc::Matrix& A, const dolfinx::fem::Form<T>& a,
                        const std::vector<std::shared_ptr<const BC>>& bcs)
{
  petsc_check(MatZeroEntries(A.mat()), "MatZeroEntries");
  dolfinx::fem::assemble_matrix(dolfinx::la::petsc::Matrix::set_block_fn(A.mat(), ADD_VALUES), a,
                                bcs);
  petsc_check(MatAssemblyBegin(A.mat(), MAT_FLUSH_ASSEMBLY), "MatAssemblyBegin");
  petsc_check(MatAssemblyEnd(A.mat(), MAT_FLUSH_ASSEMBLY), "MatAssemblyEnd");
  dolfinx::fem::set_diagonal<T>(dolfinx::la::petsc::Matrix::set_fn(A.mat(), INSERT_VALUES),
                                *a.function_spaces().at(0), bcs);
  petsc_check(MatAssemblyBegin(A.mat(), MAT_FINAL_ASSEMBLY), "MatAssemblyBegin");
  petsc_check(MatAssemblyEnd(A.mat(), MAT_FINAL_ASSEMBLY), "MatAssemblyEnd");
  // Dirichlet rows and columns both eliminated: the operators of both
  // methods are symmetric.
  petsc_check(MatSetOption(A.mat(), MAT_SYMMETRIC, PETSC_TRUE), "MatSetOption");
}

double BoxFlow::max_abs(std::span<const T> x, const std::vector<std::int32_t>& at) const
{
  double local = 0, global = 0;
  for (std::int32_t i : at)
    local = std::max(local, std::abs(x[i]));
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_MAX, _domain.mesh->comm());
  return global;
}

double BoxFlow::assemble_residual(const std::shared_ptr<const dolfinx::fem::Form<T>>& F,
                                  const std::shared_ptr<const dolfinx::fem::Form<T>>& J,
                                  Function<T>& b) const
{
  std::span<T> r = b.x()->mutable_array();
  std::fill(r.begin(), r.end(), 0.0);
  dolfinx::fem::assemble_vector<T>(r, *F);
  dolfinx::fem::apply_lifting<T>(r, {J}, {_bcs}, {_w->x()->array()}, -1.0);
  b.x()->scatter_rev(std::plus<T>());
  dolfinx::fem::set_bc<T>(r, _bcs, _w->x()->array(), -1.0);
  double local = 0;
  const std::int32_t owned = _W->dofmap()->index_map->size_local();
  for (std::int32_t i = 0; i < owned; ++i)
    local += r[i] * r[i];
  return std::sqrt(sum_all(local));
}

double BoxFlow::sum_all(double local) const
{
  double global = 0;
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_SUM, _domain.mesh->comm());
  return global;
}

void Flow3DParameters::validate() const
{
  auto fail = [](const std::string& m) { throw std::invalid_argument("flow (3D): " + m); };
  if (!std::isfinite(density) or density < 0)
    fail("density = " + str(density) + " must be finite and >= 0 [kg/m^3]");
  for (double g : gravity)
    if (!std::isfinite(g))
      fail("gravity must be finite [m/s^2]");
  if (!std::isfinite(regularization_parameter) or regularization_parameter < 0)
    fail("regularization_parameter = " + str(regularization_parameter)
         + " must be finite and >= 0 [s] (0: Newtonian)");
  if (max_iterations < 1)
    fail("max_iterations = " + std::to_string(max_iterations) + " must be >= 1");
  if (!(rtol > 0 and rtol < 1) or !(stage_rtol > 0 and stage_rtol < 1))
    fail("rtol = " + str(rtol) + ", stage_rtol = " + str(stage_rtol) + " must be in (0, 1)");
  if (!(continuation_start > 0) or !(continuation_factor > 1))
    fail("continuation_start must be > 0 and continuation_factor > 1");
  if (method == FlowMethod::interior_point)
    fail("the interior-point method is not available in 3D; use solver.method = \"newton\" or "
         "\"augmented_lagrangian\"");
  augmented.validate();
}

std::string Flow3DParameters::describe() const
{
  std::ostringstream s;
  if (method == FlowMethod::augmented_lagrangian)
  {
    const std::string alg2 = augmented.describe();
    s << "flow (3D): exact-yield Bingham, " << alg2.substr(alg2.find_first_not_of(' '))
      << "; end walls ";
  }
  else
    s << "flow (3D): regularised Bingham, Papanastasiou m = " << regularization_parameter
      << " s, Newton rtol " << rtol << ", continuation from m gamma_ref = "
      << continuation_start << " x" << continuation_factor << "; end walls ";
  s
    << (end_walls == EndWalls::slip ? "slip" : "no slip") << "; surface "
    << (surface == SurfaceCondition::rigid_lid ? "rigid lid" : "traction-free")
    << "; linear solver "
    << to_string(linear.method);
  if (linear.method == LinearMethod::iterative)
    s << " (FGMRES rtol " << linear.relative_tolerance << ", velocity "
      << linear.velocity_multigrid << ")";
  return s.str();
}

BoxFlow::BoxFlow(const meshing::BoxDomain& domain, const Flow3DParameters& parameters)
    : _domain(domain), _p(parameters)
{
  _p.validate();
  if (_domain.geometry.spans() and _p.end_walls == EndWalls::no_slip)
    throw std::invalid_argument(
        "domain.end_walls = \"no_slip\" with a pipe spanning the box (pipe_length = length): "
        "the pipe would slide through a wall that holds the soil still; use end_walls = "
        "\"slip\" (the plane-strain slab) or a shorter pipe");
  _pipe_velocity = {std::make_shared<Constant<T>>(0.0), std::make_shared<Constant<T>>(0.0)};
}

BoxFlow::~BoxFlow() = default;

void BoxFlow::set_spaces(std::shared_ptr<const FunctionSpace> W,
                         std::shared_ptr<const FunctionSpace> S)
{
  _W = std::move(W);
  _S = std::move(S);
  _w = std::make_shared<Function<T>>(_W);
  _dw = std::make_shared<Function<T>>(_W);
  _rigid_mode = std::make_shared<Function<T>>(_W);
  _viscosity = std::make_shared<Function<T>>(_S);
  _yield_stress = std::make_shared<Function<T>>(_S);
  _viscosity->name = "viscosity";
  _yield_stress->name = "yield_stress";
  auto [V, to_W] = _W->sub({0})->collapse();
  auto [Q, to_Wq] = _W->sub({1})->collapse();
  _velocity_owned.assign(to_W.begin(), to_W.begin() + 3 * V.dofmap()->index_map->size_local());
  _pressure_owned.assign(to_Wq.begin(), to_Wq.begin() + Q.dofmap()->index_map->size_local());
  create_bcs();
  _linear = std::make_unique<SaddlePointSolver>(*_W, _p.linear, "flow3d_", true);
}

void BoxFlow::switch_to_direct()
{
  _p.linear.method = LinearMethod::direct;
  _linear = std::make_unique<SaddlePointSolver>(*_W, _p.linear, "flow3d_", true);
  if (_pressure_up_to_constant)
    pin_pressure();
}

/// p = 0 at one dof of the rigid lid: the datum the direct method needs
/// (the iterative one takes the constant as its null space).
void BoxFlow::pin_pressure()
{
  const std::vector<std::int32_t> top = _domain.facet_tags->find(meshing::box_free_surface);
  auto Q = _W->sub({1});
  auto pin = smallest_global_dof(
      *Q, dolfinx::fem::locate_dofs_topological(*Q, 2, std::span<const std::int32_t>(top)));
  _bcs.push_back(
      std::make_shared<const BC>(std::make_shared<const Constant<T>>(0.0), std::move(pin), Q));
}

/// The Dirichlet conditions by boundary (BoxTag); the pipe's last, so that
/// its velocity wins on the edges it shares with a wall or symmetry plane.
void BoxFlow::create_bcs()
{
  using namespace meshing;
  const auto& tags = *_domain.facet_tags;
  auto facets = [&](std::initializer_list<int> values)
  {
    std::vector<std::int32_t> f;
    for (int v : values)
    {
      auto found = tags.find(v);
      f.insert(f.end(), found.begin(), found.end());
    }
    std::sort(f.begin(), f.end());
    return f;
  };
  auto zero = std::make_shared<const Constant<T>>(0.0);
  auto fix = [&](int component, const std::vector<std::int32_t>& f,
                 std::shared_ptr<const Constant<T>> value)
  {
    auto Vi = _W->sub({0})->sub({component});
    auto dofs = dolfinx::fem::locate_dofs_topological(*Vi, 2, std::span<const std::int32_t>(f));
    _bcs.push_back(std::make_shared<const BC>(value, std::move(dofs), Vi));
  };
  const auto walls = facets({box_bottom, box_side_wall});
  for (int i = 0; i < 3; ++i)
    fix(i, walls, zero);
  const auto ends = facets({box_end_wall});
  for (int i = 0; i < 3; ++i)
    if (i == 2 or _p.end_walls == EndWalls::no_slip)
      fix(i, ends, zero);
  fix(2, facets({box_length_symmetry}), zero);
  fix(0, facets({box_symmetry}), zero);
  if (_p.surface == SurfaceCondition::rigid_lid)
  {
    const auto top = facets({box_free_surface});
    fix(1, top, zero);
    _pressure_up_to_constant = true;
    if (_p.linear.method == LinearMethod::direct)
      pin_pressure();
  }

  const auto pipe = facets({box_pipe, box_pipe_end});
  for (int i = 0; i < 3; ++i)
  {
    fix(i, pipe, i < 2 ? _pipe_velocity[i] : zero);
    // The pipe's dofs of this component with their z, for the reaction.
    auto Vi = _W->sub({0})->sub({i});
    auto [Vc, map] = Vi->collapse();
    auto both = dolfinx::fem::locate_dofs_topological({*Vi, Vc}, 2,
                                                      std::span<const std::int32_t>(pipe));
    const std::vector<double> x = Vc.tabulate_dof_coordinates(false);
    for (std::size_t k = 0; k < both[0].size(); ++k)
    {
      _pipe_dofs.push_back({both[0][k], i});
      _pipe_dof_z.push_back(x[3 * both[1][k] + 2]);
    }
  }
}

void BoxFlow::set_uniform_rheology(double viscosity, double yield_stress)
{
  set_rheology([=](double, double, double) { return std::array{viscosity, yield_stress}; });
}

void BoxFlow::set_rheology(
    const std::function<std::array<double, 2>(double, double, double)>& rheology)
{
  const std::vector<double> x = _S->tabulate_dof_coordinates(false);
  auto eta = _viscosity->x()->mutable_array();
  auto tau = _yield_stress->x()->mutable_array();
  for (std::size_t i = 0; i < eta.size(); ++i)
  {
    const auto [e, t] = rheology(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
    if (!(std::isfinite(e) and e > 0 and std::isfinite(t) and t >= 0))
      throw std::invalid_argument("rheology at (" + str(x[3 * i]) + ", " + str(x[3 * i + 1]) + ", "
                                  + str(x[3 * i + 2]) + "): viscosity = " + str(e)
                                  + " Pa s must be > 0 and yield stress = " + str(t)
                                  + " Pa >= 0, both finite");
    eta[i] = e;
    tau[i] = t;
  }
}

void BoxFlow::set_pipe_velocity(std::array<double, 2> velocity)
{
  for (int i = 0; i < 2; ++i)
  {
    if (!std::isfinite(velocity[i]))
      throw std::invalid_argument("pipe velocity must be finite [m/s]");
    _pipe_velocity[i]->value = {velocity[i]};
  }
  if (_domain.geometry.half_width and velocity[0] != 0)
    throw std::invalid_argument(
        "domain.symmetry = \"vertical\" (the half x >= pipe_x) holds only for vertical motion: "
        "the pipe's lateral velocity is " + str(velocity[0]) + " m/s; model the full width");
}

std::array<double, 2>
BoxFlow::reaction_on(const std::vector<std::array<std::int32_t, 2>>& dofs) const
{
  std::array<double, 2> force{0, 0};
  for (int i = 0; i < 2; ++i)
  {
    std::span<T> r = _rigid_mode->x()->mutable_array();
    std::fill(r.begin(), r.end(), 0.0);
    for (auto [dof, component] : dofs)
      if (component == i)
        r[dof] = 1.0;
    // The residual tested with the rigid mode is minus the fluid's force.
    force[i] = -sum_all(dolfinx::fem::assemble_scalar(*_reaction));
  }
  return force;
}

double BoxFlow::mirror_factor() const
{
  return (_domain.geometry.half_length ? 2.0 : 1.0) * (_domain.geometry.half_width ? 2.0 : 1.0);
}

std::array<double, 2> BoxFlow::pipe_force() const
{
  auto f = reaction_on(_pipe_dofs);
  // The mirror image across the vertical plane x = pipe_x carries the
  // opposite lateral force: the whole pipe's F_x is zero (the modelled
  // half's is not).
  const double lateral = _domain.geometry.half_width ? 0.0 : f[0] * mirror_factor();
  return {lateral, f[1] * mirror_factor()};
}

std::vector<ForceSlice> BoxFlow::force_profile(int slices) const
{
  if (slices < 1)
    throw std::invalid_argument("force profile: slices = " + std::to_string(slices)
                                + " must be >= 1");
  const auto [z0, z1] = _domain.pipe_z;
  std::vector<ForceSlice> out;
  const double width = (z1 - z0) / slices;
  for (int k = 0; k < slices; ++k)
  {
    const double a = z0 + k * width, b = k + 1 == slices ? z1 : a + width;
    std::vector<std::array<std::int32_t, 2>> dofs;
    for (std::size_t d = 0; d < _pipe_dofs.size(); ++d)
    {
      const double z = _pipe_dof_z[d];
      if ((z >= a and z < b) or (k + 1 == slices and z >= b) or (k == 0 and z < a))
        dofs.push_back(_pipe_dofs[d]);
    }
    auto f = reaction_on(dofs);
    // Only the mirror across the vertical plane adds to a slice.
    const double mirror = _domain.geometry.half_width ? 2.0 : 1.0;
    out.push_back({a, b, {_domain.geometry.half_width ? 0.0 : f[0], f[1] * mirror}});
  }
  return out;
}

std::int64_t BoxFlow::num_dofs() const
{
  return _W->dofmap()->index_map->size_global() * _W->dofmap()->index_map_bs();
}

std::shared_ptr<const Function<T>> BoxFlow::solution() const { return _w; }

std::unique_ptr<BoxFlow> make_box_flow(const meshing::BoxDomain& domain,
                                       const Flow3DParameters& parameters)
{
  if (parameters.method == FlowMethod::augmented_lagrangian)
    return std::make_unique<AugmentedLagrangian3D>(domain, parameters);
  return std::make_unique<BinghamStokes3D>(domain, parameters);
}

} // namespace liquepipe
