// liquepipe — regularised Bingham Stokes flow round a pipe in a box (3D).
#include "flow/BinghamStokes3D.h"

#include "common/Log.h"
#include "common/fem_names.h"
#include "common/petsc_check.h"

#include <bingham_stokes3d.h>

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

/// Max |x_i| over the given local indices, over all ranks.
double max_abs(std::span<const T> x, const std::vector<std::int32_t>& at, MPI_Comm comm)
{
  double local = 0, global = 0;
  for (std::int32_t i : at)
    local = std::max(local, std::abs(x[i]));
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_MAX, comm);
  return global;
}

double sum_all(double local, MPI_Comm comm)
{
  double global = 0;
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_SUM, comm);
  return global;
}

/// Assemble a bilinear form with identity rows and columns at the
/// Dirichlet dofs into A (its sparsity kept between calls).
void assemble_into(dolfinx::la::petsc::Matrix& A, const dolfinx::fem::Form<T>& a,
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
  // The Hessian of the regularised dissipation, Dirichlet rows and columns
  // both eliminated.
  petsc_check(MatSetOption(A.mat(), MAT_SYMMETRIC, PETSC_TRUE), "MatSetOption");
}
} // namespace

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
}

std::string Flow3DParameters::describe() const
{
  std::ostringstream s;
  s << "flow (3D): regularised Bingham, Papanastasiou m = " << regularization_parameter
    << " s, Newton rtol " << rtol << ", continuation from m gamma_ref = " << continuation_start
    << " x" << continuation_factor << "; end walls "
    << (end_walls == EndWalls::slip ? "slip" : "no slip") << "; surface "
    << (surface == SurfaceCondition::rigid_lid ? "rigid lid" : "traction-free")
    << "; linear solver "
    << to_string(linear.method);
  if (linear.method == LinearMethod::iterative)
    s << " (FGMRES rtol " << linear.relative_tolerance << ", velocity "
      << linear.velocity_multigrid << ")";
  return s.str();
}

BinghamStokes3D::BinghamStokes3D(const meshing::BoxDomain& domain,
                                 const Flow3DParameters& parameters)
    : _domain(domain), _p(parameters)
{
  _p.validate();
  if (_domain.geometry.spans() and _p.end_walls == EndWalls::no_slip)
    throw std::invalid_argument(
        "domain.end_walls = \"no_slip\" with a pipe spanning the box (pipe_length = length): "
        "the pipe would slide through a wall that holds the soil still; use end_walls = "
        "\"slip\" (the plane-strain slab) or a shorter pipe");
  auto mesh = _domain.mesh;
  _W = std::make_shared<FunctionSpace>(
      dolfinx::fem::create_functionspace(functionspace_form_bingham_stokes3d_F, "w", mesh));
  _S = std::make_shared<FunctionSpace>(
      dolfinx::fem::create_functionspace(functionspace_form_bingham_stokes3d_F, "viscosity", mesh));
  _w = std::make_shared<Function<T>>(_W);
  _dw = std::make_shared<Function<T>>(_W);
  _rigid_mode = std::make_shared<Function<T>>(_W);
  _viscosity = std::make_shared<Function<T>>(_S);
  _yield_stress = std::make_shared<Function<T>>(_S);
  _viscosity->name = "viscosity";
  _yield_stress->name = "yield_stress";
  _m = std::make_shared<Constant<T>>(_p.regularization_parameter);
  _pipe_velocity = {std::make_shared<Constant<T>>(0.0), std::make_shared<Constant<T>>(0.0)};
  const std::map<std::string, std::shared_ptr<const Constant<T>>> constants
      = {{"density", std::make_shared<Constant<T>>(_p.density)},
         {"gravity", std::make_shared<Constant<T>>(
                         std::vector<T>(_p.gravity.begin(), _p.gravity.end()))},
         {"papanastasiou_m", _m},
         {"strain_rate_floor", std::make_shared<Constant<T>>(_p.strain_rate_floor)}};
  const std::map<std::string, std::shared_ptr<const Function<T>>> coefficients
      = {{"w", _w},
         {"rigid_mode", _rigid_mode},
         {"viscosity", _viscosity},
         {"yield_stress", _yield_stress}};
  auto form = [&](ufcx_form* f, std::vector<std::shared_ptr<const FunctionSpace>> spaces)
  {
    return std::make_shared<const dolfinx::fem::Form<T>>(
        dolfinx::fem::create_form<T>(*f, spaces, coefficients, constants, {}, mesh));
  };
  _F = form(form_bingham_stokes3d_F, {_W});
  _J = form(form_bingham_stokes3d_J, {_W, _W});
  _J_precond = form(form_bingham_stokes3d_J_precond, {_W, _W});
  _reaction = form(form_bingham_stokes3d_reaction, {});
  _dissipation = form(form_bingham_stokes3d_dissipation, {});

  auto [V, to_W] = _W->sub({0})->collapse();
  auto [Q, to_Wq] = _W->sub({1})->collapse();
  _velocity_owned.assign(to_W.begin(), to_W.begin() + 3 * V.dofmap()->index_map->size_local());
  _pressure_owned.assign(to_Wq.begin(), to_Wq.begin() + Q.dofmap()->index_map->size_local());
  create_bcs();
  _A = std::make_unique<dolfinx::la::petsc::Matrix>(dolfinx::fem::petsc::create_matrix(*_J),
                                                    false);
  if (_p.linear.method == LinearMethod::iterative)
    _P = std::make_unique<dolfinx::la::petsc::Matrix>(
        dolfinx::fem::petsc::create_matrix(*_J_precond), false);
  _linear = std::make_unique<SaddlePointSolver>(*_W, _p.linear, "flow3d_", true);
}

BinghamStokes3D::~BinghamStokes3D() = default;

/// p = 0 at one dof of the rigid lid: the datum the direct method needs
/// (the iterative one takes the constant as its null space).
void BinghamStokes3D::pin_pressure()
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
void BinghamStokes3D::create_bcs()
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

void BinghamStokes3D::set_uniform_rheology(double viscosity, double yield_stress)
{
  set_rheology([=](double, double, double) { return std::array{viscosity, yield_stress}; });
}

void BinghamStokes3D::set_rheology(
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

void BinghamStokes3D::set_pipe_velocity(std::array<double, 2> velocity)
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

/// One continuation stage: damped Newton at sharpness m to tolerance rtol.
/// Returns the last relative velocity increment (NaN if not converged).
double BinghamStokes3D::newton_stage(double m, double rtol, Flow3DStats& stats)
{
  _m->value = {m};
  MPI_Comm comm = _domain.mesh->comm();
  Function<T> b(_W);
  Vec bv = dolfinx::la::petsc::create_vector_wrap(*b.x());
  Vec dv = dolfinx::la::petsc::create_vector_wrap(*_dw->x());
  auto residual = [&]() -> double
  {
    std::span<T> r = b.x()->mutable_array();
    std::fill(r.begin(), r.end(), 0.0);
    dolfinx::fem::assemble_vector<T>(r, *_F);
    dolfinx::fem::apply_lifting<T>(r, {_J}, {_bcs}, {_w->x()->array()}, -1.0);
    b.x()->scatter_rev(std::plus<T>());
    dolfinx::fem::set_bc<T>(r, _bcs, _w->x()->array(), -1.0);
    double local = 0;
    const std::int32_t owned = _W->dofmap()->index_map->size_local();
    for (std::int32_t i = 0; i < owned; ++i)
      local += r[i] * r[i];
    return std::sqrt(sum_all(local, comm));
  };
  double norm = residual();
  // The scale of the problem: the first residual of the first (Newtonian)
  // stage. FGMRES stops at a relative linear tolerance of it too, so that
  // the last check of a converged stage (its residual at round-off) costs
  // no iterations.
  if (!(_reference_residual > 0))
    _reference_residual = norm;
  const double atol = _p.linear.relative_tolerance * _reference_residual;
  double previous = norm;
  for (int it = 0; it < _p.max_iterations; ++it)
  {
    assemble_into(*_A, *_J, _bcs);
    if (_P)
      assemble_into(*_P, *_J_precond, _bcs);
    _linear->set_operators(_A->mat(), _P ? _P->mat() : nullptr,
                           _pressure_up_to_constant and _P != nullptr);
    // Inexact Newton (Eisenstat & Walker 1996, choice 2): the linear
    // tolerance follows the residual's last reduction, between the linear
    // relative_tolerance and 1e-2; the stage still converges on its full
    // increment, so only the number of Krylov iterations changes.
    const double ratio = norm / previous;
    // The Newtonian stage (m = 0) is linear: one solve, tight.
    const double forcing = m == 0 ? 0 : it == 0 ? 1e-2 : 0.9 * ratio * ratio;
    const double linear_rtol = std::clamp(forcing, _p.linear.relative_tolerance,
                                          std::max(1e-2, _p.linear.relative_tolerance));
    _linear->set_tolerances(linear_rtol, atol);
    const int krylov = _linear->solve(bv, dv);
    stats.krylov_iterations += krylov;
    logger()->debug("3D flow, m = {:.4g} s: Newton {} residual {:.3e}, {} Krylov iteration{} "
                    "(linear rtol {:.1e})",
                    m, it + 1, norm, krylov, krylov == 1 ? "" : "s",
                    linear_rtol);
    _dw->x()->scatter_fwd();
    ++stats.newton_iterations;

    std::span<T> w = _w->x()->mutable_array();
    const std::span<const T> dw = _dw->x()->array();
    // Converged when the full Newton increment is below the tolerance: it
    // is taken without a line search (at round-off the residual need not
    // fall).
    const double du = max_abs(dw, _velocity_owned, comm);
    const double dp = max_abs(dw, _pressure_owned, comm);
    // The scales of the increments: the solution, but at least the pipe's
    // speed (and 1 um/s) and 1 Pa, so that a pipe at rest, whose velocity
    // is zero up to round-off, converges too.
    const double U = std::hypot(_pipe_velocity[0]->value[0], _pipe_velocity[1]->value[0]);
    const double u = std::max({max_abs(w, _velocity_owned, comm), U, 1e-6});
    const double p = std::max(max_abs(w, _pressure_owned, comm), 1.0);
    if (du <= rtol * u and dp <= rtol * p)
    {
      for (std::size_t i = 0; i < w.size(); ++i)
        w[i] -= dw[i];
      VecDestroy(&bv);
      VecDestroy(&dv);
      return du / u;
    }
    // Backtracking on the residual norm (halving, at most 8 times).
    std::vector<T> w0(w.begin(), w.end());
    double alpha = 1, trial = 0;
    for (int k = 0; k < 9; ++k, alpha /= 2)
    {
      for (std::size_t i = 0; i < w.size(); ++i)
        w[i] = w0[i] - alpha * dw[i];
      trial = residual();
      if (std::isfinite(trial) and trial <= (1 - 1e-4 * alpha) * norm)
        break;
    }
    if (!std::isfinite(trial))
      break;
    previous = norm;
    norm = trial;
  }
  VecDestroy(&bv);
  VecDestroy(&dv);
  return std::numeric_limits<double>::quiet_NaN();
}

Flow3DStats BinghamStokes3D::solve()
{
  if (_p.linear.method == LinearMethod::direct)
    return solve_continuation();
  const std::vector<T> start(_w->x()->array().begin(), _w->x()->array().end());
  try
  {
    return solve_continuation();
  }
  catch (const LinearSolveError& e)
  {
    // Retried once with MUMPS, which then solves this flow's later steps
    // too: a Krylov method that failed once on this mesh would again.
    logger()->warn("3D flow: {}; retrying with the direct solver (MUMPS), which is used "
                   "from now on",
                   e.what());
    _p.linear.method = LinearMethod::direct;
    _linear = std::make_unique<SaddlePointSolver>(*_W, _p.linear, "flow3d_", true);
    if (_pressure_up_to_constant)
      pin_pressure();
    _P.reset();
    std::copy(start.begin(), start.end(), _w->x()->mutable_array().begin());
    _solved = false;
    return solve_continuation();
  }
}

Flow3DStats BinghamStokes3D::solve_continuation()
{
  Flow3DStats stats;
  const double U = std::hypot(_pipe_velocity[0]->value[0], _pipe_velocity[1]->value[0]);
  const double gamma_ref = U / _domain.geometry.pipe_diameter;
  const double target = _p.regularization_parameter;
  // Stages: Newtonian (m = 0, linear), then m from continuation_start /
  // gamma_ref up by continuation_factor to the target.
  double tau_max = 0;
  for (double t : _yield_stress->x()->array())
    tau_max = std::max(tau_max, t);
  double tau_all = 0;
  MPI_Allreduce(&tau_max, &tau_all, 1, MPI_DOUBLE, MPI_MAX, _domain.mesh->comm());
  std::vector<double> stages = {0.0};
  if (target > 0 and tau_all > 0)
  {
    if (gamma_ref > 0)
      for (double m = _p.continuation_start / gamma_ref; m < target; m *= _p.continuation_factor)
        stages.push_back(m);
    stages.push_back(target);
  }
  _reference_residual = 0;
  if (_p.warm_start and _solved and target > 0)
  {
    // From the previous solution at the target m; from rest if that fails.
    std::vector<T> previous(_w->x()->array().begin(), _w->x()->array().end());
    const int before = stats.newton_iterations;
    if (!std::isnan(newton_stage(target, _p.rtol, stats)))
    {
      stats.stages = 1;
      stats.warm = stats.converged = true;
      return stats;
    }
    logger()->debug("3D flow: Newton from the previous solution failed after {} iterations; "
              "retrying from rest with the continuation in m",
              stats.newton_iterations - before);
    std::copy(previous.begin(), previous.end(), _w->x()->mutable_array().begin());
    _reference_residual = 0;
  }
  _solved = false;
  std::fill(_w->x()->mutable_array().begin(), _w->x()->mutable_array().end(), 0.0);
  for (std::size_t s = 0; s < stages.size(); ++s)
  {
    const bool last = s + 1 == stages.size();
    const double change = newton_stage(stages[s], last ? _p.rtol : _p.stage_rtol, stats);
    ++stats.stages;
    if (std::isnan(change))
      throw std::runtime_error("3D flow: Newton did not converge at Papanastasiou m = "
                               + str(stages[s]) + " s (stage " + std::to_string(s + 1) + " of "
                               + std::to_string(stages.size()) + ") in "
                               + std::to_string(_p.max_iterations)
                               + " iterations; raise solver.max_iterations or lower "
                                 "continuation_factor");
  }
  stats.converged = _solved = true;
  return stats;
}

std::array<double, 2>
BinghamStokes3D::reaction_on(const std::vector<std::array<std::int32_t, 2>>& dofs) const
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
    force[i] = -sum_all(dolfinx::fem::assemble_scalar(*_reaction), _domain.mesh->comm());
  }
  return force;
}

double BinghamStokes3D::mirror_factor() const
{
  return (_domain.geometry.half_length ? 2.0 : 1.0) * (_domain.geometry.half_width ? 2.0 : 1.0);
}

std::array<double, 2> BinghamStokes3D::pipe_force() const
{
  auto f = reaction_on(_pipe_dofs);
  return {f[0] * mirror_factor(), f[1] * mirror_factor()};
}

std::vector<ForceSlice> BinghamStokes3D::force_profile(int slices) const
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
    out.push_back({a, b, {f[0] * mirror, f[1] * mirror}});
  }
  return out;
}

double BinghamStokes3D::dissipation() const
{
  return sum_all(dolfinx::fem::assemble_scalar(*_dissipation), _domain.mesh->comm());
}

std::int64_t BinghamStokes3D::num_dofs() const
{
  return _W->dofmap()->index_map->size_global() * _W->dofmap()->index_map_bs();
}

std::shared_ptr<const Function<T>> BinghamStokes3D::solution() const { return _w; }

} // namespace liquepipe
