// liquepipe — exact-yield Bingham flow round a pipe in a box by ALG2 (3D).
#include "flow/AugmentedLagrangian3D.h"

#include "common/Log.h"
#include "common/fem_names.h"
#include "flow/FastAdmm.h"
#include "flow/StrainPoints.h"

#include <augmented_lagrangian3d.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/Constant.h>
#include <dolfinx/fem/DofMap.h>
#include <dolfinx/fem/Expression.h>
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
constexpr int k6 = 6; ///< components of a symmetric 3x3 tensor (xx yy zz xy xz yz)

/// s:s of a symmetric tensor stored as (xx yy zz xy xz yz).
inline double contraction(const double* s)
{
  return s[0] * s[0] + s[1] * s[1] + s[2] * s[2]
         + 2 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5]);
}

/// The stress norm |s| = sqrt(s:s / 2): tau in simple shear (Eq. 1).
inline double stress_norm(const double* s) { return std::sqrt(contraction(s) / 2); }
} // namespace

AugmentedLagrangian3D::AugmentedLagrangian3D(const meshing::BoxDomain& domain,
                                             const Flow3DParameters& parameters)
    : BoxFlow(domain, parameters)
{
  auto mesh = _domain.mesh;
  // (the viscosity is read by the dissipation, not by the Stokes step)
  auto space = [&](const char* name, auto* form)
  {
    return std::make_shared<FunctionSpace>(dolfinx::fem::create_functionspace(form, name, mesh));
  };
  auto* stokes = functionspace_form_augmented_lagrangian3d_F;
  set_spaces(space("w", stokes),
             space("viscosity", functionspace_form_augmented_lagrangian3d_dissipation));
  auto T6 = space("strain", stokes);
  _strain_hat = std::make_shared<Function<T>>(T6);
  _multiplier_hat = std::make_shared<Function<T>>(T6);
  _points = std::make_unique<StrainPoints>(*mesh);
  _r_constant = std::make_shared<Constant<T>>(1.0);

  // The cells whose dofs hold a pipe dof (the support of the rigid mode):
  // the reaction is integrated over these only.
  std::vector<char> on_pipe(_w->x()->array().size(), 0);
  for (auto [dof, component] : _pipe_dofs)
    on_pipe[dof] = 1;
  std::vector<std::int32_t> cells;
  auto dofmap = _W->dofmap();
  for (std::int32_t c : _points->cells())
    for (std::int32_t dof : dofmap->cell_dofs(c))
      if (on_pipe[dof])
      {
        cells.push_back(c);
        break;
      }
  _pipe_cells = std::make_shared<dolfinx::mesh::MeshTags<std::int32_t>>(
      mesh, 3, cells, std::vector<std::int32_t>(cells.size(), 1));

  const std::map<std::string, std::shared_ptr<const Constant<T>>> constants
      = {{"density", std::make_shared<Constant<T>>(_p.density)},
         {"gravity", std::make_shared<Constant<T>>(
                         std::vector<T>(_p.gravity.begin(), _p.gravity.end()))},
         {"augmentation", _r_constant}};
  const std::map<std::string, std::shared_ptr<const Function<T>>> coefficients
      = {{"w", _w},
         {"rigid_mode", _rigid_mode},
         {"strain", _strain_hat},
         {"multiplier", _multiplier_hat},
         {"viscosity", _viscosity},
         {"yield_stress", _yield_stress}};
  auto form = [&](ufcx_form* f, std::vector<std::shared_ptr<const FunctionSpace>> spaces,
                  const dolfinx::mesh::MeshTags<std::int32_t>* cells = nullptr)
  {
    std::map<dolfinx::fem::IntegralType, const dolfinx::mesh::MeshTags<std::int32_t>*> subdomains;
    if (cells)
      subdomains[dolfinx::fem::IntegralType::cell] = cells;
    return std::make_shared<const dolfinx::fem::Form<T>>(
        dolfinx::fem::create_form<T>(*f, spaces, coefficients, constants, subdomains, mesh));
  };
  _F = form(form_augmented_lagrangian3d_F, {_W});
  _J = form(form_augmented_lagrangian3d_J, {_W, _W});
  _J_precond = form(form_augmented_lagrangian3d_J_precond, {_W, _W});
  _reaction = form(form_augmented_lagrangian3d_reaction, {}, _pipe_cells.get());
  _dissipation = form(form_augmented_lagrangian3d_dissipation, {});
  _gravity_power = form(form_augmented_lagrangian3d_gravity_power, {});
  auto expr = [&](ufcx_expression* e)
  {
    return std::make_shared<const dolfinx::fem::Expression<T>>(
        dolfinx::fem::create_expression<T>(*e, coefficients, constants, mesh));
  };
  _strain_rate_expr = expr(expression_augmented_lagrangian3d_strain_rate_at_points);
  _rheology_expr = expr(expression_augmented_lagrangian3d_rheology_at_points);
  const std::size_t n = std::size_t(_points->num_cells()) * _points->points_per_cell() * k6;
  _d.assign(n, 0.0);
  _lam.assign(n, 0.0);
  _A = std::make_unique<dolfinx::la::petsc::Matrix>(dolfinx::fem::petsc::create_matrix(*_J),
                                                    false);
  if (_p.linear.method == LinearMethod::iterative)
    _P = std::make_unique<dolfinx::la::petsc::Matrix>(
        dolfinx::fem::petsc::create_matrix(*_J_precond), false);
}

AugmentedLagrangian3D::~AugmentedLagrangian3D() = default;

/// Choose r = factor (max eta + max tau_y / gamma_ref) (or the given r) and
/// build the operator, unless the one in use is within 3x of it: ALG2
/// converges for any r > 0, and a build costs many iterations' solves.
void AugmentedLagrangian3D::prepare(double gamma_ref)
{
  const auto& a = _p.augmented;
  double r = a.augmentation;
  if (!(r > 0))
  {
    double local[2] = {0, 0};
    for (double e : _viscosity->x()->array())
      local[0] = std::max(local[0], e);
    for (double t : _yield_stress->x()->array())
      local[1] = std::max(local[1], t);
    MPI_Allreduce(MPI_IN_PLACE, local, 2, MPI_DOUBLE, MPI_MAX, _domain.mesh->comm());
    r = a.augmentation_factor * (local[0] + local[1] / gamma_ref);
  }
  if (_built and r <= 3 * _r and r >= _r / 3)
    return;
  _r = r;
  _r_constant->value = {_r};
  assemble_symmetric(*_A, *_J, _bcs);
  if (_P)
    assemble_symmetric(*_P, *_J_precond, _bcs);
  _linear->set_operators(_A->mat(), _P ? _P->mat() : nullptr,
                         _pressure_up_to_constant and _P != nullptr);
  ++_builds;
  _built = true;
  logger()->debug("3D ALG2: operator built with r = {:.4g} Pa s ({} build{})", _r, _builds,
                  _builds == 1 ? "" : "s");
}

/// (b) The pointwise projection of the trial stress and (c) the multiplier
/// update at every strain point; returns the largest strain-rate mismatch
/// gamma_dot(e(u) - d) and the combined residual of the fast-ADMM restart
/// (this rank's).
std::pair<double, double> AugmentedLagrangian3D::project(const std::vector<double>& E,
                                                         const std::vector<double>& l_hat,
                                                         const std::vector<double>& d_hat,
                                                         std::vector<double>& d_new,
                                                         std::vector<double>& l_new) const
{
  const double r = _r;
  const std::vector<double> rheo = _points->at_points(*_rheology_expr); // (tau_y, eta)
  double mismatch = 0, combined = 0;
  for (std::size_t i = 0, q = 0; i < d_hat.size(); i += k6, ++q)
  {
    const double tau_y = rheo[2 * q], eta = rheo[2 * q + 1];
    double th[k6], gap[k6], dd[k6], dl[k6];
    for (int c = 0; c < k6; ++c)
      th[c] = l_hat[i + c] + 2 * r * E[i + c];
    const double nt = stress_norm(th);
    // gamma_dot(d) = (|theta| - tau_y)/(eta + r) along theta, 0 in a plug.
    const double s = nt > tau_y ? (nt - tau_y) / ((eta + r) * 2 * nt) : 0.0;
    for (int c = 0; c < k6; ++c)
    {
      d_new[i + c] = s * th[c];
      gap[c] = E[i + c] - d_new[i + c];
      l_new[i + c] = l_hat[i + c] + 2 * r * gap[c];
      dd[c] = d_new[i + c] - d_hat[i + c];
      dl[c] = l_new[i + c] - l_hat[i + c];
    }
    mismatch = std::max(mismatch, std::sqrt(2 * contraction(gap)));
    combined += contraction(dl) / r + r * contraction(dd);
  }
  return {mismatch, combined};
}

/// |dissipation - (power of the pipe + power of gravity)| / dissipation of
/// the modelled part (floored): zero at the solution only.
double AugmentedLagrangian3D::work_gap(const std::array<double, 2>& R, double floor)
{
  _points->to_dg1(_d, k6, *_strain_hat);
  const double Dw = sum_all(dolfinx::fem::assemble_scalar(*_dissipation));
  const double G = sum_all(dolfinx::fem::assemble_scalar(*_gravity_power));
  const double input
      = -(R[0] * _pipe_velocity[0]->value[0] + R[1] * _pipe_velocity[1]->value[0]) + G;
  return std::abs(Dw - input) / std::max(Dw, floor);
}

Flow3DStats AugmentedLagrangian3D::solve()
{
  if (_p.linear.method == LinearMethod::direct)
    return iterate();
  const std::vector<T> w0(_w->x()->array().begin(), _w->x()->array().end());
  const std::vector<double> d0 = _d, l0 = _lam;
  try
  {
    return iterate();
  }
  catch (const LinearSolveError& e)
  {
    logger()->warn("3D flow (ALG2): {}; retrying with the direct solver (MUMPS), which is used "
                   "from now on",
                   e.what());
    switch_to_direct();
    _P.reset();
    _built = false;
    std::copy(w0.begin(), w0.end(), _w->x()->mutable_array().begin());
    _d = d0;
    _lam = l0;
    return iterate();
  }
}

Flow3DStats AugmentedLagrangian3D::iterate()
{
  const auto& a = _p.augmented;
  Flow3DStats stats;
  const double U = std::hypot(_pipe_velocity[0]->value[0], _pipe_velocity[1]->value[0]);
  const double D = _domain.geometry.pipe_diameter;
  const double gamma_ref = U > 0 ? U / D : a.reference_shear_rate;
  prepare(gamma_ref);
  if (!(_p.warm_start and _solved))
  {
    std::fill(_w->x()->mutable_array().begin(), _w->x()->mutable_array().end(), 0.0);
    std::fill(_d.begin(), _d.end(), 0.0);
    std::fill(_lam.begin(), _lam.end(), 0.0);
  }
  stats.warm = _p.warm_start and _solved;
  _solved = false;
  double eta_max = 0, tau_max = 0;
  for (double e : _viscosity->x()->array())
    eta_max = std::max(eta_max, e);
  for (double t : _yield_stress->x()->array())
    tau_max = std::max(tau_max, t);
  // Force scale: the plastic and viscous resistance of the modelled pipe.
  const double length = _domain.pipe_z[1] - _domain.pipe_z[0];
  const double force_floor = mirror_factor() * D * length * (tau_max + eta_max * gamma_ref);

  Function<T> b(_W);
  Vec bv = dolfinx::la::petsc::create_vector_wrap(*b.x());
  Vec dv = dolfinx::la::petsc::create_vector_wrap(*_dw->x());
  struct Guard
  {
    Vec& b;
    Vec& d;
    ~Guard()
    {
      VecDestroy(&b);
      VecDestroy(&d);
    }
  } guard{bv, dv};
  const std::size_t n = _d.size();
  std::vector<double> d_hat = _d, l_hat = _lam, d_new(n), l_new(n);
  std::deque<std::array<double, 2>> history;
  double alpha = 1, c_prev = std::numeric_limits<double>::infinity(), mismatch = 0;
  double previous_norm = 0;
  std::span<T> w = _w->x()->mutable_array();
  for (int k = 1; k <= a.max_iterations; ++k)
  {
    // (a) Stokes step with viscosity r at (d_hat, lam_hat): one solve of the
    // constant operator for the correction dw.
    _points->to_dg1(d_hat, k6, *_strain_hat);
    _points->to_dg1(l_hat, k6, *_multiplier_hat);
    const double norm = assemble_residual(_F, _J, b);
    if (!(_reference_residual > 0))
      _reference_residual = norm;
    _linear->set_tolerances(_p.linear.relative_tolerance,
                            _p.linear.relative_tolerance * _reference_residual);
    // ALG2 converges linearly: the correction is nearly the last one scaled
    // by the ratio of the residuals, a start that saves Krylov iterations
    // (the solve still meets its tolerance).
    const bool guess = k > 1 and previous_norm > 0;
    if (guess)
      for (T& x : _dw->x()->mutable_array())
        x *= norm / previous_norm;
    previous_norm = norm;
    const int krylov = _linear->solve(bv, dv, guess);
    stats.krylov_iterations += krylov;
    _dw->x()->scatter_fwd();
    const std::span<const T> dw = _dw->x()->array();
    for (std::size_t i = 0; i < w.size(); ++i)
      w[i] -= dw[i];
    const std::array<double, 2> R = pipe_force(); // of this Stokes step's (d_hat, lam_hat)

    // (b) projection, (c) multiplier update, then the extrapolation.
    const std::vector<double> E = _points->at_points(*_strain_rate_expr);
    auto [local_mismatch, combined] = project(E, l_hat, d_hat, d_new, l_new);
    MPI_Allreduce(&local_mismatch, &mismatch, 1, MPI_DOUBLE, MPI_MAX, _domain.mesh->comm());
    combined = sum_all(combined);
    const double beta = fast_admm_extrapolate(
        a.accelerate, combined, alpha, c_prev,
        {_d, _lam, _d_step, _lam_step, d_hat, l_hat, d_new, l_new});
    stats.newton_iterations = k;
    history.push_back(R);
    if (int(history.size()) > a.window + 1)
      history.pop_front();
    bool settled = int(history.size()) == a.window + 1;
    if (settled)
    {
      const auto &h0 = history.front(), &h1 = history.back();
      settled = std::hypot(h1[0] - h0[0], h1[1] - h0[1])
                <= a.force_tolerance * std::max(std::hypot(h1[0], h1[1]), force_floor);
    }
    double gap = 0;
    const bool trace = k % 50 == 0 or k < 4;
    if (settled or trace)
      gap = work_gap({R[0] / mirror_factor(), R[1] / mirror_factor()},
                     1e-3 * force_floor / mirror_factor() * gamma_ref * D);
    if (trace)
      logger()->debug("3D ALG2 {:5d}: mismatch {:.3e} gamma_ref, F = ({:.6g}, {:.6g}) N, work "
                      "gap {:.2e}, {} Krylov iteration{}{}",
                      k, mismatch / gamma_ref, R[0], R[1], gap, krylov, krylov == 1 ? "" : "s",
                      beta > 0 ? "" : " (restart)");
    if (!std::isfinite(mismatch) or !std::isfinite(R[0]) or !std::isfinite(R[1]))
      throw std::runtime_error("3D flow (ALG2): the iterate is not finite after "
                               + std::to_string(k) + " iterations");
    // A pipe at rest does no work: the balance reads dissipation = power
    // of gravity, both zero for the soil at rest up to the linear solver's
    // round-off (an iterative solve leaves ~1e-8 W on the Towhata box),
    // so it is no criterion there.
    if (settled and mismatch <= a.tolerance * gamma_ref
        and (gap <= a.force_tolerance or !(U > 0)))
    {
      stats.converged = _solved = true;
      break;
    }
  }
  // The forms read the (d, lam) of the last Stokes step: its force.
  _points->to_dg1(_d_step, k6, *_strain_hat);
  _points->to_dg1(_lam_step, k6, *_multiplier_hat);
  stats.stages = 1;
  if (!stats.converged)
  {
    std::ostringstream m;
    m << "3D flow (ALG2): the strain-rate mismatch is " << mismatch / gamma_ref
      << " x gamma_ref (tolerance " << a.tolerance << ") after " << a.max_iterations
      << " iterations; raise augmented_lagrangian.max_iterations";
    throw std::runtime_error(m.str());
  }
  return stats;
}

double AugmentedLagrangian3D::dissipation() const
{
  // The dissipation form reads d: that of the last Stokes step.
  return sum_all(dolfinx::fem::assemble_scalar(*_dissipation));
}

double AugmentedLagrangian3D::rigid_fraction() const
{
  double rigid = 0, all = 0;
  const std::size_t owned
      = std::size_t(_points->num_owned_cells()) * _points->points_per_cell() * k6;
  for (std::size_t i = 0; i < owned; i += k6)
  {
    all += 1;
    rigid += contraction(&_d[i]) == 0 ? 1 : 0;
  }
  return sum_all(rigid) / std::max(sum_all(all), 1.0);
}

} // namespace liquepipe
