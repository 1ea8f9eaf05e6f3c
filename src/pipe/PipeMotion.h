// liquepipe — how each component of the rigid pipe moves: free (paper
// Eq. 9, with mass, weight, fluid force and spring) or prescribed by a
// velocity history from the scene (e.g. the lateral dragging of Towhata et
// al. 1999 at constant velocity), for which the fluid force is the output.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace liquepipe
{

/// @brief A piecewise-linear velocity history v(t) [m/s]: linear between the
/// table entries, held at the last value after the last time. Rest -> ramp
/// -> constant -> stop is one table, e.g. t = [0, 4, 4.1, 24, 24.1],
/// v = [0, 0, 0.008, 0.008, 0].
struct VelocityHistory
{
  std::vector<double> time;     ///< [s], strictly increasing, time[0] = 0
  std::vector<double> velocity; ///< [m/s], one per time

  /// @brief The history v = 0 at all times.
  static VelocityHistory rest() { return {{0.0}, {0.0}}; }

  /// @brief Throws std::invalid_argument (what is wrong, with the index).
  void validate() const;
  /// v(t) [m/s].
  double at(double t) const;
  /// Exact displacement int_{t0}^{t1} v dt [m] (piecewise quadratic in t1).
  double travel(double t0, double t1) const;
  /// max |v| over all times [m/s].
  double max_speed() const;
  /// The first table time after t (by more than 1e-12 relative), or +infinity.
  double next_breakpoint(double t) const;
  /// True if v = 0 at every time.
  bool is_rest() const;
  /// The extreme displacements min/max over s in [0, t_end] of travel(0, s) [m].
  std::array<double, 2> travel_range(double t_end) const;
};

/// How one component of the pipe velocity is determined.
enum class MotionPolicy
{
  /// Eq. (9): M dv/dt = W + F_fluid + F_struct; the velocity is an unknown
  /// solved with the flow (implicit coupling).
  free,
  /// v(t) from a VelocityHistory; the fluid force is the result.
  prescribed
};

/// @brief The motion policy of each pipe velocity component (x, y).
struct PipeMotionParameters
{
  std::array<MotionPolicy, 2> policy = {MotionPolicy::free, MotionPolicy::free};
  /// Used for prescribed components (ignored for free ones).
  std::array<VelocityHistory, 2> velocity
      = {VelocityHistory::rest(), VelocityHistory::rest()};

  bool prescribed(int i) const { return policy[i] == MotionPolicy::prescribed; }
  bool any_free() const { return !prescribed(0) or !prescribed(1); }
  /// True if a prescribed component moves at some time (not only held at rest).
  bool prescribed_motion() const
  {
    return (prescribed(0) and !velocity[0].is_rest())
           or (prescribed(1) and !velocity[1].is_rest());
  }
  /// The prescribed velocity at t (0 for free components) [m/s].
  std::array<double, 2> prescribed_velocity(double t) const;
  /// max over [t0, t1] of the speed |v| of the prescribed components [m/s].
  double max_prescribed_speed(double t0, double t1) const;
  /// The earliest table time of a prescribed component after t (or +inf).
  double next_breakpoint(double t) const;
  /// Unit vector of the prescribed motion (its largest velocity), or {0, 0}
  /// if nothing prescribed moves.
  std::array<double, 2> prescribed_direction() const;
  /// @brief Throws std::invalid_argument naming the component.
  void validate() const;
  std::string describe() const;
};

} // namespace liquepipe
