// liquepipe — bounded nonlinear least squares for calibration: Levenberg–
// Marquardt on scaled parameters with forward-difference Jacobians, whose
// model evaluations come in batches (run side by side on MPI rank groups).
//
// Why not PETSc TAO (TAOBRGN / TAOPOUNDERS): TAO asks for one residual or
// one Jacobian at a time, through callbacks; here the n runs of a Jacobian
// and several damping trials (λ, 10λ, 100λ, ... one per rank group) are
// evaluated at once, which is where the wall time goes (each evaluation is
// a whole `liquepipe run`). TAO's bounded solvers would serialise the trials.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace liquepipe::calibration
{

/// One model evaluation asked for by the method.
struct Point
{
  Eigen::VectorXd x;       ///< scaled parameters
  std::string purpose;     ///< "start", "jacobian" or "trial"
  int iteration = 0;
};

/// What the caller returns for a point: the weighted residual r = sqrt(w)
/// (y - d), or ok = false (a run that failed).
struct Residual
{
  Eigen::VectorXd r;
  bool ok = false;
  std::string error; ///< why it failed
  std::size_t id = 0; ///< the caller's number of this evaluation (carried, not used)
};

/// Settings of the method (all relative to the scaled parameters x ~ 1).
struct LeastSquaresOptions
{
  double difference_step = 1e-2; ///< forward-difference step h = step max(|x|, 1)
  double tolerance = 1e-3;       ///< converged when a step is below this (relative)
  double damping = 1e-2;         ///< initial Marquardt λ
  int max_evaluations = 60;      ///< model evaluations in all
  int trials_per_batch = 1;      ///< damping values tried at once (one per rank group)
  std::vector<std::string> names; ///< of the parameters, for messages
};

/// The result of a fit.
struct LeastSquaresResult
{
  Eigen::VectorXd x;          ///< the last accepted point
  Residual residual;          ///< at x
  Eigen::MatrixXd jacobian;   ///< ∂r/∂x at x (valid if has_jacobian)
  bool has_jacobian = false;
  /// "converged", "max_runs", "failed" or "interrupted"
  std::string status = "converged";
  std::string reason;
  int iterations = 0;
  double cost_start = 0;      ///< 1/2 |r|² at the start
  double cost = 0;            ///< at x
};

/// Callbacks of a fit.
struct LeastSquaresModel
{
  /// Evaluate a batch of points (collective: every rank gets every result).
  std::function<std::vector<Residual>(const std::vector<Point>&)> evaluate;
  /// The signal that interrupted the runs, or 0.
  std::function<int()> interrupted = [] { return 0; };
  /// Told of every accepted step: (iteration, cost before, cost after, λ, x).
  std::function<void(int, double, double, double, const Eigen::VectorXd&)> on_step
      = [](int, double, double, double, const Eigen::VectorXd&) {};
};

/// @brief Minimise 1/2 |r(x)|² over lower <= x <= upper by Levenberg–
/// Marquardt: a forward-difference Jacobian at the current point (n
/// evaluations in one batch, each step away from a bound), damped
/// Gauss–Newton steps (λ diag(JᵀJ)) projected onto the bounds, with
/// parameters at a bound whose gradient points out held there;
/// `trials_per_batch` damping values λ·10^j tried at once, the best that
/// lowers the misfit accepted (λ then /10), else λ·10^trials. Stops when
/// the undamped step is below `tolerance` or would lower the misfit by
/// less than 1e-6 (relative), when an accepted step is that small, when no
/// damping lowers the misfit, at max_evaluations (n kept in reserve for the
/// Jacobian at the fit), on a failed start or Jacobian run, or when
/// interrupted. The Jacobian at the fit is evaluated for the statistics.
LeastSquaresResult bounded_levenberg_marquardt(const LeastSquaresModel& model,
                                               const Eigen::VectorXd& x0,
                                               const Eigen::VectorXd& lower,
                                               const Eigen::VectorXd& upper,
                                               const LeastSquaresOptions& options);

} // namespace liquepipe::calibration
