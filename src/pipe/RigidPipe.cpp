#include "pipe/RigidPipe.h"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace liquepipe
{

double RigidPipeParameters::structural_stiffness() const
{
  if (!std::isnan(stiffness))
    return stiffness;
  // Mid-span deflection of a cantilever of length L under a uniform load q:
  // w = 17 q L^4 / (384 E I), so K = q / w (paper: K^-1 = (17/384) L^4/(E I)).
  return 384.0 * youngs_modulus * second_moment / (17.0 * std::pow(length, 4));
}

double RigidPipeParameters::mass() const
{
  const double bore
      = std::numbers::pi * outer_diameter * outer_diameter / 4 - wall_area;
  return density * wall_area + contents_density * bore;
}

double RigidPipeParameters::net_upward_force(double fluid_density) const
{
  return hydrostatic_force(fluid_density, outer_diameter, gravity)[1] + weight()[1];
}

double RigidPipeParameters::stiffness_for_equilibrium(double w_eq, double fluid_density) const
{
  return net_upward_force(fluid_density) / w_eq;
}

std::array<double, 2> RigidPipeParameters::weight() const
{
  return {mass() * gravity[0], mass() * gravity[1]};
}

void RigidPipeParameters::validate() const
{
  auto require = [](bool ok, const std::string& what)
  {
    if (!ok)
      throw std::invalid_argument("pipe parameters: " + what);
  };
  require(outer_diameter > 0, "outer diameter must be > 0 m");
  require(wall_area > 0
              and wall_area <= std::numbers::pi * outer_diameter * outer_diameter / 4,
          "wall area must be in (0, pi D^2/4]");
  require(density >= 0 and contents_density >= 0, "densities must be >= 0");
  require(std::isnan(stiffness) ? (youngs_modulus > 0 and second_moment > 0 and length > 0)
                                 : stiffness >= 0,
          "give a stiffness >= 0 or E, I and L > 0");
  require(mass_factor >= 0, "mass factor must be >= 0");
}

std::string RigidPipeParameters::describe() const
{
  std::ostringstream s;
  s << "Rigid pipe (per unit length, SI):\n"
    << "  D = " << outer_diameter << " m, A_p = " << wall_area
    << " m2, rho_p = " << density << " kg/m3, contents " << contents_density
    << " kg/m3 -> mass " << mass() << " kg/m, weight " << -weight()[1] << " N/m\n"
    << "  K_struct = " << structural_stiffness() << " N/m2";
  if (!std::isnan(stiffness_equilibrium))
    s << " (for the no-soil equilibrium w = " << 1e3 * stiffness_equilibrium << " mm)";
  else
    s << (!std::isnan(stiffness) ? " (given)" : " (= 384 E I/(17 L^4), cantilever mid-section)");
  s << ", inertial mass factor " << mass_factor;
  return s.str();
}

RigidPipe::RigidPipe(const RigidPipeParameters& parameters,
                     const PipeMotionParameters& motion,
                     std::array<double, 2> displacement,
                     std::array<double, 2> velocity)
    : _p(parameters), _motion(motion),
      _free({!motion.prescribed(0), !motion.prescribed(1)}), _w(displacement),
      _v(velocity)
{
  _p.validate();
  _motion.validate();
  const auto v0 = _motion.prescribed_velocity(0.0);
  for (int i = 0; i < 2; ++i)
    if (!_free[i])
      _v[i] = v0[i];
}

RigidPipe::Coefficients RigidPipe::coefficients(double dt) const
{
  if (order() == 1)
    return {1.0, 0.0, 1.0};
  // Variable-step BDF2 with step ratio r = dt/dt_prev:
  // w_new - (1+r)^2/(1+2r) w + r^2/(1+2r) w_prev = (1+r)/(1+2r) dt v_new.
  const double r = dt / _dt_prev;
  return {(1 + r) * (1 + r) / (1 + 2 * r), r * r / (1 + 2 * r),
          (1 + r) / (1 + 2 * r)};
}

PipeVelocityLaw RigidPipe::velocity_law(double dt) const
{
  // Eq. (9) with the same BDF formula for w and v:
  //   M (v_new - a1 v + a2 v_prev)/(b dt) = W + F_fluid - K w_new,
  //   w_new = a1 w - a2 w_prev + b dt v_new
  // => [M/(b dt) + K b dt] v_new - F_fluid
  //      = W - K (a1 w - a2 w_prev) + M (a1 v - a2 v_prev)/(b dt).
  const auto [a1, a2, b] = coefficients(dt);
  const double M = _p.inertial_mass(), K = _p.structural_stiffness();
  const auto W = _p.weight();
  PipeVelocityLaw law;
  for (int i = 0; i < 2; ++i)
  {
    law.free[i] = _free[i];
    if (!_free[i])
      continue;
    law.stiffness[i] = M / (b * dt) + K * b * dt;
    law.load[i] = W[i] - K * (a1 * _w[i] - a2 * _w_prev[i])
                  + M * (a1 * _v[i] - a2 * _v_prev[i]) / (b * dt);
  }
  return law;
}

std::array<double, 2> RigidPipe::displacement_after(double dt,
                                                    std::array<double, 2> v) const
{
  const auto [a1, a2, b] = coefficients(dt);
  std::array<double, 2> w;
  for (int i = 0; i < 2; ++i)
    w[i] = _free[i] ? a1 * _w[i] - a2 * _w_prev[i] + b * dt * v[i]
                    : _w[i] + _motion.velocity[i].travel(_t, _t + dt);
  return w;
}

std::array<double, 2> RigidPipe::prescribed_velocity(double dt) const
{
  return _motion.prescribed_velocity(_t + dt);
}

std::array<double, 2> RigidPipe::predicted_displacement(double dt) const
{
  std::array<double, 2> w;
  for (int i = 0; i < 2; ++i)
  {
    double acc = _has_previous ? (_v[i] - _v_prev[i]) / _dt_prev : 0.0;
    if (order() == 1)
      acc = 0;
    w[i] = _free[i] ? _w[i] + dt * _v[i] + 0.5 * dt * dt * acc
                    : _w[i] + _motion.velocity[i].travel(_t, _t + dt);
  }
  return w;
}

std::array<double, 2> RigidPipe::predicted_velocity(double dt) const
{
  std::array<double, 2> v = _v;
  if (_has_previous)
    for (int i = 0; i < 2; ++i)
      v[i] += dt * (_v[i] - _v_prev[i]) / _dt_prev;
  const auto vp = prescribed_velocity(dt);
  for (int i = 0; i < 2; ++i)
    if (!_free[i])
      v[i] = vp[i];
  return v;
}

double RigidPipe::error_estimate(double dt, std::array<double, 2> w_new) const
{
  // Milne's device with constant-step constants. Backward Euler: w - y =
  // +h^2/2 y'' and the explicit Euler predictor w_pred - y = -h^2/2 y'', so
  // the error is (w - w_pred)/2. BDF2: w - y = +2/9 h^3 y''' and the Taylor
  // predictor above (acceleration from the last two velocities) w_pred - y =
  // -5/12 h^3 y''', so w - w_pred = 23/36 h^3 y''' and the error is
  // 8/23 (w - w_pred).
  const auto wp = predicted_displacement(dt);
  const double c = milne_constant(order());
  return c * std::hypot(w_new[0] - wp[0], w_new[1] - wp[1]);
}

void RigidPipe::accept(double dt, std::array<double, 2> v_new, double t_new)
{
  const auto w_new = displacement_after(dt, v_new);
  _w_prev = _w;
  _v_prev = _v;
  _w = w_new;
  _t = std::isnan(t_new) ? _t + dt : t_new;
  const auto vp = _motion.prescribed_velocity(_t);
  for (int i = 0; i < 2; ++i)
    _v[i] = _free[i] ? v_new[i] : vp[i];
  _dt_prev = dt;
  _has_previous = true;
}

void RigidPipe::impose(double dt, std::array<double, 2> w_new, std::array<double, 2> v_new)
{
  _w_prev = _w;
  _v_prev = _v;
  _w = w_new;
  _v = v_new;
  _t += dt;
  _dt_prev = dt;
  _has_previous = true;
}

std::array<double, 2> RigidPipe::structural_force() const
{
  const double K = _p.structural_stiffness();
  return {_free[0] ? -K * _w[0] : 0.0, _free[1] ? -K * _w[1] : 0.0};
}

std::array<double, 2>
RigidPipe::static_equilibrium(std::array<double, 2> F_other) const
{
  const double K = _p.structural_stiffness();
  const auto W = _p.weight();
  return {_free[0] ? (W[0] + F_other[0]) / K : 0.0,
          _free[1] ? (W[1] + F_other[1]) / K : 0.0};
}

void RigidPipe::save_state(io::StateArchive& a, const std::string& prefix) const
{
  a.put(prefix + "state", std::vector<double>{_w[0], _w[1], _v[0], _v[1], _w_prev[0],
                                              _w_prev[1], _v_prev[0], _v_prev[1], _t,
                                              _dt_prev, double(_has_previous)});
}

void RigidPipe::load_state(const io::StateArchive& a, const std::string& prefix)
{
  const auto& s = a.array(prefix + "state", 11);
  _w = {s[0], s[1]};
  _v = {s[2], s[3]};
  _w_prev = {s[4], s[5]};
  _v_prev = {s[6], s[7]};
  _t = s[8];
  _dt_prev = s[9];
  _has_previous = s[10] != 0;
}

} // namespace liquepipe
