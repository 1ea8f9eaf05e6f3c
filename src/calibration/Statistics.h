// liquepipe — the statistics of a least-squares fit: quantiles of the normal
// and Student-t distributions (Boost.Math).
#pragma once

namespace liquepipe::calibration
{

/// @brief The quantile z with P(Z <= z) = p of the standard normal.
/// @pre 0 < p < 1
double normal_quantile(double p);

/// @brief The quantile t with P(T <= t) = p of Student's t with `nu`
/// degrees of freedom (nu > 0, not necessarily whole).
/// @pre 0 < p < 1, nu > 0
double student_t_quantile(double p, double nu);

} // namespace liquepipe::calibration
