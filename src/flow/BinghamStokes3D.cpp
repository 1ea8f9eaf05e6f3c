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
std::string str(double v)
{
  std::ostringstream s;
  s << v;
  return s.str();
}
} // namespace


BinghamStokes3D::BinghamStokes3D(const meshing::BoxDomain& domain,
                                 const Flow3DParameters& parameters)
    : BoxFlow(domain, parameters)
{
  auto mesh = _domain.mesh;
  set_spaces(std::make_shared<FunctionSpace>(dolfinx::fem::create_functionspace(
                 functionspace_form_bingham_stokes3d_F, "w", mesh)),
             std::make_shared<FunctionSpace>(dolfinx::fem::create_functionspace(
                 functionspace_form_bingham_stokes3d_F, "viscosity", mesh)));
  _m = std::make_shared<Constant<T>>(_p.regularization_parameter);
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
  _A = std::make_unique<dolfinx::la::petsc::Matrix>(dolfinx::fem::petsc::create_matrix(*_J),
                                                    false);
  if (_p.linear.method == LinearMethod::iterative)
    _P = std::make_unique<dolfinx::la::petsc::Matrix>(
        dolfinx::fem::petsc::create_matrix(*_J_precond), false);
}

BinghamStokes3D::~BinghamStokes3D() = default;

/// One continuation stage: damped Newton at sharpness m to tolerance rtol.
/// Returns the last relative velocity increment (NaN if not converged).
double BinghamStokes3D::newton_stage(double m, double rtol, Flow3DStats& stats)
{
  _m->value = {m};
  Function<T> b(_W);
  Vec bv = dolfinx::la::petsc::create_vector_wrap(*b.x());
  Vec dv = dolfinx::la::petsc::create_vector_wrap(*_dw->x());
  auto residual = [&] { return assemble_residual(_F, _J, b); };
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
    assemble_symmetric(*_A, *_J, _bcs);
    if (_P)
      assemble_symmetric(*_P, *_J_precond, _bcs);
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
    const double du = max_abs(dw, _velocity_owned);
    const double dp = max_abs(dw, _pressure_owned);
    // The scales of the increments: the solution, but at least the pipe's
    // speed (and 1 um/s) and 1 Pa, so that a pipe at rest, whose velocity
    // is zero up to round-off, converges too.
    const double U = std::hypot(_pipe_velocity[0]->value[0], _pipe_velocity[1]->value[0]);
    const double u = std::max({max_abs(w, _velocity_owned), U, 1e-6});
    const double p = std::max(max_abs(w, _pressure_owned), 1.0);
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
    switch_to_direct();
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

double BinghamStokes3D::dissipation() const
{
  return sum_all(dolfinx::fem::assemble_scalar(*_dissipation));
}

} // namespace liquepipe
