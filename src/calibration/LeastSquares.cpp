#include "calibration/LeastSquares.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace liquepipe::calibration
{
namespace
{
using Eigen::MatrixXd;
using Eigen::VectorXd;

double cost_of(const Residual& r)
{
  return r.ok ? 0.5 * r.r.squaredNorm() : std::numeric_limits<double>::infinity();
}

double relative_step(const VectorXd& a, const VectorXd& b)
{
  double d = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i)
    d = std::max(d, std::abs(a[i] - b[i]) / std::max(std::abs(b[i]), 1.0));
  return d;
}

/// The state of one fit: the current point and what the method has spent.
class Fit
{
public:
  Fit(const LeastSquaresModel& model, const VectorXd& lower, const VectorXd& upper,
      const LeastSquaresOptions& o)
      : _model(model), _lo(lower), _hi(upper), _o(o), _n(lower.size())
  {
  }

  LeastSquaresResult run(const VectorXd& x0);

private:
  const LeastSquaresModel& _model;
  VectorXd _lo, _hi;
  LeastSquaresOptions _o;
  Eigen::Index _n;
  int _used = 0;
  LeastSquaresResult _res;
  // The Gauss–Newton system at the current point and the free parameters.
  MatrixXd _A;
  VectorXd _g;
  std::vector<bool> _free;
  double _amax = 0;

  int runs_left() const { return _o.max_evaluations - _used; }
  std::string name(Eigen::Index i) const
  {
    return std::size_t(i) < _o.names.size() ? _o.names[i] : fmt::format("parameter {}", i + 1);
  }
  std::vector<Residual> evaluate(const std::vector<Point>& batch)
  {
    _used += int(batch.size());
    return _model.evaluate(batch);
  }
  bool interrupted() const { return _model.interrupted() != 0; }
  bool jacobian();
  VectorXd damped_step(double lambda, bool& clamped) const;
  bool gauss_newton_converged();
  enum class Trials { accepted, converged, stopped };
  Trials try_steps(double& lambda);
};

bool Fit::jacobian()
{
  if (runs_left() < int(_n))
  {
    _res.status = "max_runs";
    _res.reason = fmt::format("calibration.max_runs = {} reached", _o.max_evaluations);
    return false;
  }
  std::vector<Point> batch;
  VectorXd h(_n);
  for (Eigen::Index i = 0; i < _n; ++i)
  {
    VectorXd xi = _res.x;
    h[i] = _o.difference_step * std::max(std::abs(_res.x[i]), 1.0);
    if (xi[i] + h[i] > _hi[i])
      h[i] = -h[i];
    // The step actually taken (bounds narrower than two steps clip it).
    xi[i] = std::clamp(xi[i] + h[i], _lo[i], _hi[i]);
    h[i] = xi[i] - _res.x[i];
    if (h[i] == 0)
    {
      _res.status = "failed";
      _res.reason = fmt::format("{}: the bounds leave no room for a finite-difference step",
                                name(i));
      return false;
    }
    batch.push_back(Point{xi, "jacobian", _res.iterations});
  }
  const std::vector<Residual> r = evaluate(batch);
  _res.jacobian.resize(_res.residual.r.size(), _n);
  for (Eigen::Index i = 0; i < _n; ++i)
  {
    if (!r[i].ok)
    {
      _res.status = interrupted() ? "interrupted" : "failed";
      _res.reason = fmt::format("the finite-difference run for {} failed ({})", name(i),
                                r[i].error);
      return false;
    }
    _res.jacobian.col(i) = (r[i].r - _res.residual.r) / h[i];
  }
  _res.has_jacobian = true;
  return true;
}

/// x + dx with (JᵀJ + λ diag(JᵀJ)) dx = -Jᵀr over the free parameters,
/// projected onto the bounds; `clamped` if the projection cut it.
VectorXd Fit::damped_step(double lambda, bool& clamped) const
{
  clamped = false;
  std::vector<Eigen::Index> idx;
  for (Eigen::Index i = 0; i < _n; ++i)
    if (_free[i])
      idx.push_back(i);
  const Eigen::Index k = Eigen::Index(idx.size());
  MatrixXd B(k, k);
  VectorXd rhs(k);
  for (Eigen::Index a = 0; a < k; ++a)
  {
    for (Eigen::Index b = 0; b < k; ++b)
      B(a, b) = _A(idx[a], idx[b]);
    B(a, a) += lambda * std::max(_A(idx[a], idx[a]), 1e-12 * _amax + 1e-300);
    rhs[a] = -_g[idx[a]];
  }
  VectorXd xn = _res.x;
  if (k == 0)
    return xn;
  const Eigen::LDLT<MatrixXd> ldlt(B);
  const VectorXd dx = ldlt.solve(rhs);
  if (ldlt.info() != Eigen::Success or !dx.allFinite())
    return xn;
  for (Eigen::Index a = 0; a < k; ++a)
  {
    const Eigen::Index i = idx[a];
    xn[i] = std::clamp(_res.x[i] + dx[a], _lo[i], _hi[i]);
    clamped = clamped or xn[i] != _res.x[i] + dx[a];
  }
  return xn;
}

/// Converged when even the undamped (Gauss–Newton) step is below the
/// tolerance, or would lower the misfit by < 1e-6 (relative): no trial runs
/// are spent at the noise floor. Only for a step inside the bounds: a
/// clipped one says nothing.
bool Fit::gauss_newton_converged()
{
  bool clamped = false;
  const VectorXd xg = damped_step(1e-12, clamped);
  const double dxg = relative_step(xg, _res.x);
  const VectorXd d = xg - _res.x;
  const double predicted = -_g.dot(d) - 0.5 * d.dot(_A * d);
  if (clamped or !(dxg <= _o.tolerance or predicted <= 1e-6 * _res.cost))
    return false;
  _res.reason = dxg <= _o.tolerance
                    ? fmt::format("the Gauss-Newton step {:.2g} (relative) is below "
                                  "calibration.tolerance",
                                  dxg)
                    : fmt::format("the Gauss-Newton step would lower the misfit by "
                                  "{:.2g} (relative) < 1e-6",
                                  predicted / _res.cost);
  return true;
}

/// Damping trials λ·10^j, j = 0 ... trials_per_batch - 1 at once; the best
/// that lowers the misfit is accepted.
Fit::Trials Fit::try_steps(double& lambda)
{
  while (true)
  {
    // n runs stay in reserve for the Jacobian at the accepted point.
    const int count = std::min(_o.trials_per_batch, runs_left() - int(_n));
    if (count < 1)
    {
      _res.status = "max_runs";
      _res.reason = fmt::format("calibration.max_runs = {} reached", _o.max_evaluations);
      return Trials::stopped;
    }
    std::vector<Point> batch;
    std::vector<double> lambdas;
    for (int j = 0; j < count; ++j)
    {
      bool clamped = false;
      lambdas.push_back(lambda * std::pow(10.0, j));
      batch.push_back(Point{damped_step(lambdas.back(), clamped), "trial", _res.iterations});
    }
    const std::vector<Residual> r = evaluate(batch);
    int best = -1;
    for (int j = 0; j < count; ++j)
      if (r[j].ok and cost_of(r[j]) < _res.cost
          and (best < 0 or cost_of(r[j]) < cost_of(r[best])))
        best = j;
    if (best >= 0)
    {
      const double dxmax = relative_step(batch[best].x, _res.x);
      const double cost = cost_of(r[best]);
      const double reduction = (_res.cost - cost) / _res.cost;
      _model.on_step(_res.iterations, _res.cost, cost, lambdas[best], batch[best].x);
      _res.x = batch[best].x;
      _res.residual = r[best];
      _res.cost = cost;
      _res.has_jacobian = false;
      lambda = std::max(lambdas[best] / 10, 1e-12);
      if (!(dxmax <= _o.tolerance or reduction <= 1e-6))
        return Trials::accepted;
      _res.reason = dxmax <= _o.tolerance
                        ? fmt::format("relative parameter step {:.2g} <= calibration.tolerance",
                                      dxmax)
                        : fmt::format("the misfit decreased by {:.2g} (relative) < 1e-6",
                                      reduction);
      // The Jacobian at the fit, for the statistics; the fit stands if one
      // of its runs fails.
      const std::string converged_because = _res.reason;
      if (!interrupted() and !jacobian() and _res.status == "failed")
      {
        _res.status = "converged";
        _res.reason = converged_because + "; no statistics: " + _res.reason;
      }
      return Trials::converged;
    }
    lambda *= std::pow(10.0, count);
    if (lambda > 1e10)
    {
      _res.reason = "no step lowers the misfit (a minimum within the runs' numerical noise)";
      return Trials::converged;
    }
    if (interrupted())
      return Trials::stopped;
  }
}

LeastSquaresResult Fit::run(const VectorXd& x0)
{
  _res.x = x0;
  _res.residual = evaluate({Point{x0, "start", 0}})[0];
  _res.cost = _res.cost_start = cost_of(_res.residual);
  if (!_res.residual.ok)
  {
    _res.status = interrupted() ? "interrupted" : "failed";
    _res.reason = "the run at the start values failed: " + _res.residual.error;
    return _res;
  }
  double lambda = _o.damping;
  while (!interrupted())
  {
    if (!jacobian() or interrupted())
      break;
    ++_res.iterations;
    _A = _res.jacobian.transpose() * _res.jacobian;
    _g = _res.jacobian.transpose() * _res.residual.r;
    if (_res.cost == 0)
    {
      _res.reason = "the curve is matched exactly";
      break;
    }
    // Parameters at a bound with the gradient pushing out stay there.
    _free.assign(_n, true);
    for (Eigen::Index i = 0; i < _n; ++i)
      if ((_res.x[i] <= _lo[i] and _g[i] > 0) or (_res.x[i] >= _hi[i] and _g[i] < 0))
        _free[i] = false;
    _amax = _A.diagonal().maxCoeff();
    if (gauss_newton_converged())
    {
      --_res.iterations; // no step taken
      break;
    }
    if (try_steps(lambda) != Trials::accepted)
      break;
  }
  if (interrupted())
  {
    _res.status = "interrupted";
    _res.reason = "interrupted";
  }
  return _res;
}
} // namespace

LeastSquaresResult bounded_levenberg_marquardt(const LeastSquaresModel& model,
                                               const VectorXd& x0, const VectorXd& lower,
                                               const VectorXd& upper,
                                               const LeastSquaresOptions& options)
{
  Fit fit(model, lower, upper, options);
  return fit.run(x0);
}

} // namespace liquepipe::calibration
