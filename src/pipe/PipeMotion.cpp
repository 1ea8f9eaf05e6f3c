#include "pipe/PipeMotion.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

namespace liquepipe
{

void VelocityHistory::validate() const
{
  if (time.empty())
    throw std::invalid_argument("the velocity table is empty");
  if (time.size() != velocity.size())
    throw std::invalid_argument("the time and velocity lists have different "
                                "lengths ("
                                + std::to_string(time.size()) + " and "
                                + std::to_string(velocity.size()) + ")");
  for (std::size_t i = 0; i < time.size(); ++i)
    if (!std::isfinite(time[i]) or !std::isfinite(velocity[i]))
      throw std::invalid_argument("entry " + std::to_string(i)
                                  + " of the velocity table is not finite");
  if (time[0] != 0)
    throw std::invalid_argument("the velocity table must start at t = 0 s");
  for (std::size_t i = 1; i < time.size(); ++i)
    if (!(time[i] > time[i - 1]))
      throw std::invalid_argument(fmt::format(
          "the times must be strictly increasing (entry {}: {:g} s after {:g} "
          "s); write a velocity jump as a short ramp",
          i, time[i], time[i - 1]));
}

double VelocityHistory::at(double t) const
{
  if (t <= time.front())
    return velocity.front();
  if (t >= time.back())
    return velocity.back();
  const std::size_t k
      = std::upper_bound(time.begin(), time.end(), t) - time.begin();
  const double s = (t - time[k - 1]) / (time[k] - time[k - 1]);
  return (1 - s) * velocity[k - 1] + s * velocity[k];
}

double VelocityHistory::travel(double t0, double t1) const
{
  if (t1 < t0)
    return -travel(t1, t0);
  // Trapezoidal rule between t0, the table times inside (t0, t1) and t1:
  // exact for a piecewise-linear v.
  double sum = 0, a = t0;
  while (a < t1)
  {
    const double b = std::min(next_breakpoint(a), t1);
    sum += 0.5 * (at(a) + at(b)) * (b - a);
    a = b;
  }
  return sum;
}

double VelocityHistory::max_speed() const
{
  double m = 0;
  for (double v : velocity)
    m = std::max(m, std::abs(v));
  return m;
}

double VelocityHistory::next_breakpoint(double t) const
{
  // A clock a rounding error short of a table time has reached it.
  auto it = std::upper_bound(time.begin(), time.end(),
                             t + 1e-12 * std::max(1.0, std::abs(t)));
  return it == time.end() ? std::numeric_limits<double>::infinity() : *it;
}

bool VelocityHistory::is_rest() const { return max_speed() == 0; }

std::array<double, 2> VelocityHistory::travel_range(double t_end) const
{
  // x(s) is piecewise quadratic: its extremes lie at 0, t_end, the table
  // times and the zero crossings of v.
  std::vector<double> s = {0.0, t_end};
  for (std::size_t i = 0; i < time.size(); ++i)
  {
    if (time[i] < t_end)
      s.push_back(time[i]);
    if (i + 1 < time.size() and velocity[i] * velocity[i + 1] < 0)
    {
      const double tz = time[i] + (time[i + 1] - time[i]) * velocity[i]
                                      / (velocity[i] - velocity[i + 1]);
      if (tz < t_end)
        s.push_back(tz);
    }
  }
  std::array<double, 2> range = {0.0, 0.0};
  for (double t : s)
  {
    const double x = travel(0, t);
    range[0] = std::min(range[0], x);
    range[1] = std::max(range[1], x);
  }
  return range;
}

std::array<double, 2> PipeMotionParameters::prescribed_velocity(double t) const
{
  return {prescribed(0) ? velocity[0].at(t) : 0.0,
          prescribed(1) ? velocity[1].at(t) : 0.0};
}

double PipeMotionParameters::max_prescribed_speed(double t0, double t1) const
{
  // Both components are linear between the merged table times, so |v| is
  // convex there: its maximum is at t0, t1 or a table time in between.
  std::vector<double> times = {t0, t1};
  for (int i = 0; i < 2; ++i)
    if (prescribed(i))
      for (double t : velocity[i].time)
        if (t > t0 and t < t1)
          times.push_back(t);
  double m = 0;
  for (double t : times)
  {
    const auto v = prescribed_velocity(t);
    m = std::max(m, std::hypot(v[0], v[1]));
  }
  return m;
}

double PipeMotionParameters::next_breakpoint(double t) const
{
  double b = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 2; ++i)
    if (prescribed(i))
      b = std::min(b, velocity[i].next_breakpoint(t));
  return b;
}

std::array<double, 2> PipeMotionParameters::prescribed_direction() const
{
  // The velocity vector at the table time of the largest prescribed speed.
  std::array<double, 2> best = {0, 0};
  double best_speed = 0;
  for (int i = 0; i < 2; ++i)
    if (prescribed(i))
      for (double t : velocity[i].time)
      {
        const auto v = prescribed_velocity(t);
        const double s = std::hypot(v[0], v[1]);
        if (s > best_speed)
          best_speed = s, best = {v[0] / s, v[1] / s};
      }
  return best;
}

void PipeMotionParameters::validate() const
{
  const char* names[] = {"x", "y"};
  for (int i = 0; i < 2; ++i)
    if (prescribed(i))
    {
      try
      {
        velocity[i].validate();
      }
      catch (const std::invalid_argument& e)
      {
        throw std::invalid_argument(std::string("prescribed ") + names[i]
                                    + " velocity: " + e.what());
      }
    }
}

std::string PipeMotionParameters::describe() const
{
  std::ostringstream s;
  s << "Pipe motion:";
  const char* names[] = {"x", "y"};
  for (int i = 0; i < 2; ++i)
  {
    s << "\n  " << names[i] << ": ";
    if (!prescribed(i))
    {
      s << "free (Eq. 9: weight, fluid force, spring, inertia)";
      continue;
    }
    const VelocityHistory& h = velocity[i];
    if (h.is_rest())
    {
      s << "prescribed, at rest";
      continue;
    }
    s << "prescribed, piecewise linear v(t):";
    for (std::size_t k = 0; k < h.time.size(); ++k)
      s << (k ? ", " : " ") << "(" << h.time[k] << " s, " << h.velocity[k]
        << " m/s)";
    s << ", held after the last entry";
  }
  return s.str();
}

} // namespace liquepipe
