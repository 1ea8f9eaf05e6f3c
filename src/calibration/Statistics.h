// liquepipe — the statistics of a least-squares fit: the linearised
// covariance from an SVD of the Jacobian, confidence intervals (Boost.Math
// quantiles), correlations and identifiability.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

namespace liquepipe::calibration
{

/// @brief The quantile z with P(Z <= z) = p of the standard normal.
/// @pre 0 < p < 1
double normal_quantile(double p);

/// @brief The quantile t with P(T <= t) = p of Student's t with `nu`
/// degrees of freedom (nu > 0, not necessarily whole).
/// @pre 0 < p < 1, nu > 0
double student_t_quantile(double p, double nu);

/// (JᵀJ)⁺ of a Jacobian, from the SVD of J with its columns normalised:
/// JᵀJ itself is never formed, so no digits are lost to its squared
/// condition number.
struct NormalInverse
{
  Eigen::MatrixXd inverse;     ///< (JᵀJ)⁺, directions below 1e-7 of the largest singular value dropped
  std::vector<bool> unbounded; ///< a dropped direction involves the parameter: its variance is infinite
  double condition = 0;        ///< of the column-normalised JᵀJ: (s_max / s_min)²
};

/// @brief (JᵀJ)⁺ by a bidiagonal divide-and-conquer SVD (Eigen's BDCSVD) of
/// J D⁻¹, D the column norms (zero columns: unbounded, condition infinite).
NormalInverse normal_inverse(const Eigen::MatrixXd& J);

/// What the statistics need besides the Jacobian.
struct FitData
{
  std::vector<double> value;        ///< fitted parameters
  /// Their bounds: reported, not used. No statistic depends on them (a
  /// bound's width says nothing about how well the curve sets a value).
  std::vector<double> lower, upper;
  /// Per parameter, its typical magnitude (same units; 0: none): the scale
  /// r = max(|value|, typical) of "a 10 % change" and of the ±50 % interval
  /// criterion. Needed where the value is 0 or near it (a start time, a
  /// gain that may vanish), where 10 % of |value| is no change at all.
  /// Empty: all 0.
  std::vector<double> typical;
  double cost = 0;            ///< 1/2 |r|² at the fit
  std::size_t points = 0;     ///< m data points
  double sigma = 0;           ///< measurement standard deviation; 0: from the residual
  double confidence = 0.95;   ///< of the intervals
  double resolution = 0;      ///< of the curve [quantity units]
  std::string unit;           ///< of the quantity (messages)
};

/// Per parameter and for the fit.
struct FitStatistics
{
  double sigma = 0;           ///< used: given, or sqrt(2 S / (m - n))
  double quantile = 0;        ///< t (or z) of the confidence level
  double condition = 0;
  std::vector<double> standard_error, ci_lower, ci_upper;
  /// rms change of the curve for a change of 0.1 r of the parameter, r =
  /// max(|value|, typical), the others refitted (linearised) [quantity
  /// units]; NaN where r = 0 (a value of 0 without a typical magnitude)
  std::vector<double> change_10_percent;
  std::vector<std::vector<double>> correlation;
  std::vector<std::string> poorly_determined; ///< why ("" if determined)
};

/// @brief Linearised statistics at a fit: covariance σ² (JᵀJ)⁺ with J =
/// ∂r/∂p in physical units; Student-t intervals (normal when σ is given);
/// a parameter is poorly determined when the curve does not depend on it
/// (singular), when a 10 % change of it (0.1 r, r = max(|p|,
/// data.typical)) moves the curve by less than the resolution, or when its
/// interval is wider than ±50 % (of r). The bounds play no part. A value
/// of 0 without a typical magnitude cannot be judged so: its 10 % change
/// is NaN and the reason says to give one. A J without columns (no
/// Jacobian at the fit) gives NaN statistics but σ and the quantile.
FitStatistics fit_statistics(const Eigen::MatrixXd& J, const FitData& data);

} // namespace liquepipe::calibration
