// liquepipe tests — analytic and published reference values, shared by tests.
#pragma once

#include <cmath>
#include <numbers>

namespace liquepipe::reference
{

/// @brief Terzaghi's series solution for u_e(z, t) [Pa] with the triangular
/// initial condition u_e(z,0) = gamma' z, drained top (z = 0) and impervious
/// base (z = H): u = sum_m 2 gamma' H (-1)^m / M^2 sin(M z/H) exp(-M^2 Tv),
/// M = pi (2m + 1)/2. Converged to double precision for Tv >= 1e-4.
inline double terzaghi_triangular(double z, double Tv, double H,
                                  double gamma_b)
{
  double sum = 0;
  for (int m = 0; m < 100000; ++m)
  {
    const double M = std::numbers::pi * (2 * m + 1) / 2;
    const double decay = std::exp(-M * M * Tv);
    const double term = 2 * gamma_b * H * (m % 2 ? -1.0 : 1.0) / (M * M)
                        * std::sin(M * z / H) * decay;
    sum += term;
    if (decay / (M * M) < 1e-18)
      break;
  }
  return sum;
}

/// @brief The 1D series solution for a uniform initial excess pore pressure
/// of 1 on 0 <= x <= a, impervious at x = 0 and drained at x = a:
/// u = sum_m 2 (-1)^m / M cos(M x/a) exp(-M^2 Tv), M = pi (2m + 1)/2,
/// Tv = c_v t / a^2. With terzaghi_triangular() it gives the exact solution
/// of a rectangle drained on two adjacent sides (a product of 1D solutions).
/// Converged to double precision for Tv >= 1e-4.
inline double drained_one_side_uniform(double x, double Tv, double a)
{
  double sum = 0;
  for (int m = 0; m < 100000; ++m)
  {
    const double M = std::numbers::pi * (2 * m + 1) / 2;
    const double decay = std::exp(-M * M * Tv);
    sum += 2 * (m % 2 ? -1.0 : 1.0) / M * std::cos(M * x / a) * decay;
    if (decay / M < 1e-18)
      break;
  }
  return sum;
}

/// @brief Average degree of consolidation for the triangular initial
/// condition: U = 1 - sum_m 4 (-1)^m / M^3 exp(-M^2 Tv).
inline double terzaghi_triangular_degree(double Tv)
{
  double sum = 0;
  for (int m = 0; m < 100000; ++m)
  {
    const double M = std::numbers::pi * (2 * m + 1) / 2;
    const double decay = std::exp(-M * M * Tv);
    sum += 4 * (m % 2 ? -1.0 : 1.0) / (M * M * M) * decay;
    if (decay / (M * M * M) < 1e-18)
      break;
  }
  return 1 - sum;
}

} // namespace liquepipe::reference
