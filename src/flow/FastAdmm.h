// liquepipe — the fast-ADMM extrapolation of the augmented Lagrangian
// methods (AugmentedLagrangian in 2D, AugmentedLagrangian3D): Nesterov's
// acceleration with restart (Goldstein, O'Donoghue, Setzer & Baraniuk 2014).
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

namespace liquepipe
{

/// @brief The fields of one ALG2 iteration: the split strain rate d and the
/// multiplier lam (current iterate), those the last Stokes step read
/// (d_step, lam_step: the iterate's force is their reaction), the
/// extrapolated ones the next Stokes step reads (d_hat, lam_hat) and the
/// new projected ones (d_new, lam_new), all at the strain points.
struct AdmmFields
{
  std::vector<double>&d, &lam, &d_step, &lam_step, &d_hat, &lam_hat, &d_new, &lam_new;
};

/// @brief One extrapolation step: while the combined residual falls the
/// next (d_hat, lam_hat) are extrapolated from the new iterate with
/// Nesterov's weight, after a rise the plain iterate is taken (restart).
/// The Stokes step's (d_hat, lam_hat) move to (d_step, lam_step) and the new
/// iterate to (d, lam).
/// @param[in] accelerate false: plain ALG2 (weight 0)
/// @param[in] combined the combined residual of this iteration
/// @param[in,out] alpha Nesterov's alpha (1 at the start)
/// @param[in,out] c_prev the last combined residual (infinity at the start)
/// @return the extrapolation weight (0 at a restart)
inline double fast_admm_extrapolate(bool accelerate, double combined, double& alpha,
                                    double& c_prev, const AdmmFields& f)
{
  const std::size_t n = f.d.size();
  double beta = 0;
  if (accelerate and combined < 0.999 * c_prev)
  {
    const double alpha_next = 0.5 * (1 + std::sqrt(1 + 4 * alpha * alpha));
    beta = (alpha - 1) / alpha_next;
    alpha = alpha_next;
    c_prev = combined;
  }
  else
  {
    alpha = 1;
    c_prev = accelerate ? c_prev / 0.999 : combined;
  }
  f.d_step.swap(f.d_hat);
  f.lam_step.swap(f.lam_hat);
  f.d_hat.resize(n);
  f.lam_hat.resize(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    f.d_hat[i] = f.d_new[i] + beta * (f.d_new[i] - f.d[i]);
    f.lam_hat[i] = f.lam_new[i] + beta * (f.lam_new[i] - f.lam[i]);
  }
  f.d.swap(f.d_new);
  f.lam.swap(f.lam_new);
  return beta;
}

} // namespace liquepipe
