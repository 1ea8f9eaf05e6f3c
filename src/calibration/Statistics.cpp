#include "Statistics.h"

#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>

namespace liquepipe::calibration
{

double normal_quantile(double p)
{
  return boost::math::quantile(boost::math::normal_distribution<double>(), p);
}

double student_t_quantile(double p, double nu)
{
  return boost::math::quantile(boost::math::students_t_distribution<double>(nu), p);
}

} // namespace liquepipe::calibration
