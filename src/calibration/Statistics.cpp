#include "calibration/Statistics.h"

#include <cmath>
#include <limits>

#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <fmt/format.h>

namespace liquepipe::calibration
{
namespace
{
constexpr double nan = std::numeric_limits<double>::quiet_NaN();
constexpr double inf = std::numeric_limits<double>::infinity();
} // namespace

double normal_quantile(double p)
{
  return boost::math::quantile(boost::math::normal_distribution<double>(), p);
}

double student_t_quantile(double p, double nu)
{
  return boost::math::quantile(boost::math::students_t_distribution<double>(nu), p);
}

NormalInverse normal_inverse(const Eigen::MatrixXd& J)
{
  const Eigen::Index n = J.cols();
  NormalInverse out;
  out.inverse = Eigen::MatrixXd::Zero(n, n);
  out.unbounded.assign(n, false);
  Eigen::VectorXd d = J.colwise().norm();
  Eigen::MatrixXd Jn = J;
  for (Eigen::Index i = 0; i < n; ++i)
  {
    if (d[i] > 0)
      Jn.col(i) /= d[i];
    else
      out.unbounded[i] = true;
  }
  const Eigen::BDCSVD<Eigen::MatrixXd> svd(Jn, Eigen::ComputeThinV);
  const Eigen::VectorXd s = svd.singularValues();
  const Eigen::MatrixXd& V = svd.matrixV();
  const double smax = s.size() ? s.maxCoeff() : 0;
  const double smin = s.size() ? s.minCoeff() : 0;
  out.condition = smin > 0 ? (smax / smin) * (smax / smin) : inf;
  // Directions whose singular value is below 1e-7 of the largest (1e-14
  // in JᵀJ's eigenvalues) carry no information: dropped, and a parameter
  // they involve has an infinite variance.
  for (Eigen::Index k = 0; k < s.size(); ++k)
  {
    if (s[k] > 1e-7 * smax)
      out.inverse.noalias() += V.col(k) * V.col(k).transpose() / (s[k] * s[k]);
    else
      for (Eigen::Index i = 0; i < n; ++i)
        if (std::abs(V(i, k)) > 1e-6)
          out.unbounded[i] = true;
  }
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j)
      out.inverse(i, j) = d[i] > 0 and d[j] > 0 ? out.inverse(i, j) / (d[i] * d[j]) : 0.0;
  return out;
}

FitStatistics fit_statistics(const Eigen::MatrixXd& J, const FitData& f)
{
  const std::size_t n = f.value.size();
  const double m = double(f.points), nu = m - double(n);
  FitStatistics st;
  st.sigma = f.sigma > 0 ? f.sigma : (nu > 0 ? std::sqrt(2 * f.cost / nu) : nan);
  st.quantile = f.sigma > 0 ? normal_quantile(0.5 + f.confidence / 2)
                            : student_t_quantile(0.5 + f.confidence / 2, std::max(nu, 1.0));
  st.standard_error.assign(n, nan);
  st.ci_lower.assign(n, nan);
  st.ci_upper.assign(n, nan);
  st.change_10_percent.assign(n, nan);
  st.correlation.assign(n, std::vector<double>(n, nan));
  st.poorly_determined.assign(n, "");
  if (J.cols() == 0)
  {
    st.condition = nan; // no Jacobian at the fit: nothing but sigma and the quantile
    return st;
  }
  const NormalInverse ni = normal_inverse(J);
  st.condition = ni.condition;
  const Eigen::MatrixXd& C = ni.inverse;
  for (std::size_t i = 0; i < n; ++i)
  {
    const bool unbounded = ni.unbounded[i];
    const double se = unbounded ? inf : st.sigma * std::sqrt(C(i, i));
    st.standard_error[i] = se;
    st.ci_lower[i] = f.value[i] - st.quantile * se;
    st.ci_upper[i] = f.value[i] + st.quantile * se;
    for (std::size_t j = 0; j < n; ++j)
      st.correlation[i][j]
          = C(i, i) > 0 and C(j, j) > 0 ? C(i, j) / std::sqrt(C(i, i) * C(j, j)) : nan;
    // The scale of "10 %": the value's magnitude, or the parameter's
    // typical magnitude where the value is smaller (demos/studies/README.md,
    // "The method"); never the bounds, whose width is arbitrary (before:
    // 1e-3 (upper - lower) at p = 0, so a start time in [0, 1e12] s was
    // judged on a change of 1e8 s).
    const double typical = i < f.typical.size() ? f.typical[i] : 0.0;
    const double ref = std::max(std::abs(f.value[i]), typical);
    st.change_10_percent[i]
        = unbounded ? 0.0 : (ref > 0 ? 0.1 * ref / std::sqrt(m * C(i, i)) : nan);
    if (unbounded)
      st.poorly_determined[i] = "the curve does not depend on it (singular JtJ)";
    else if (!(ref > 0))
      st.poorly_determined[i]
          = "its value is 0 and it has no typical magnitude: a 10 % change of 0 is no "
            "change, so how well the curve sets it is not judged (give the parameter's "
            "`typical` magnitude)";
    else if (!(st.change_10_percent[i] >= f.resolution) and f.resolution > 0)
      st.poorly_determined[i] = fmt::format(
          "a {} change (the others refitted) moves the curve by {:.3g} {} rms, below the "
          "data resolution {:.3g} {} (data.resolution x the data's range)",
          ref > std::abs(f.value[i]) ? fmt::format("{:g} (10 % of its typical magnitude)", 0.1 * ref)
                                     : std::string("10 %"),
          st.change_10_percent[i], f.unit, f.resolution, f.unit);
    else if (std::isfinite(se) and st.quantile * se > 0.5 * ref)
      st.poorly_determined[i] = fmt::format("its {:g} % confidence interval is +-{:.0f} %",
                                            100 * f.confidence, 100 * st.quantile * se / ref);
  }
  return st;
}

} // namespace liquepipe::calibration
