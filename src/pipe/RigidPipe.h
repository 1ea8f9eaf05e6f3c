// liquepipe — the rigid pipe of paper Eq. (9): translation under weight,
// fluid force and an elastic restoring force, discretised in time.
#pragma once

#include "format/StateArchive.h"

#include "flow/FlowSolver.h"
#include "pipe/PipeMotion.h"

#include <array>
#include <limits>
#include <string>

namespace liquepipe
{

/// @brief Milne's device with constant-step constants: the local error of a
/// step of order 1 (backward Euler) or 2 (BDF2) is this times the distance
/// of the result to the explicit Taylor prediction (RigidPipe::error_estimate).
inline double milne_constant(int order) { return order == 1 ? 0.5 : 8.0 / 23.0; }

/// @brief Pipe cross-section and structure, per unit length, SI units.
/// Defaults: Table 1, pipe 3 (HDPE, D = 200 mm).
struct RigidPipeParameters
{
  double outer_diameter = 0.2;  ///< D_p [m]
  double wall_area = 0.017;     ///< A_p [m^2], cross-section of the wall (Table 1)
  double density = 950;         ///< rho_p [kg/m^3] (HDPE)
  /// Density of what fills the bore, pi D^2/4 - A_p [kg/m^3]: 0 = empty (air),
  /// 1000 = water-filled.
  double contents_density = 0;
  /// K_struct [N/m^2], >= 0 (0: no spring); NaN (default): from the
  /// cantilever, K = 384 E I / (17 L^4) (mid-section under uniform load).
  double stiffness = std::numeric_limits<double>::quiet_NaN();
  /// The no-soil equilibrium w [m] that `stiffness` was chosen for (NaN:
  /// the stiffness was given, or comes from the cantilever); for describe().
  double stiffness_equilibrium = std::numeric_limits<double>::quiet_NaN();
  double youngs_modulus = 1.1e9; ///< E_p [Pa]
  double second_moment = 2.3e-5; ///< I_p [m^4]
  double length = 3;             ///< L_p [m]
  /// Inertial mass = mass_factor x the pipe's mass; the weight is unchanged
  /// (0 = quasi-static pipe). For studies of the coupling only.
  double mass_factor = 1;
  std::array<double, 2> gravity = {0, -9.81}; ///< [m/s^2]

  /// K_struct [N/m^2].
  double structural_stiffness() const;
  /// Mass per unit length of pipe and contents [kg/m].
  double mass() const;
  /// Inertial mass per unit length [kg/m].
  double inertial_mass() const { return mass_factor * mass(); }
  /// Weight per unit length (W_i of Eq. 9) [N/m].
  std::array<double, 2> weight() const;
  /// @brief The K_struct [N/m^2] that puts the pipe at rest at `w_eq` [m]
  /// above its start without soil strength: (buoyancy + weight)_y / w_eq,
  /// the buoyancy of a fluid of `fluid_density` (hydrostatic_force).
  /// @pre the net upward force is > 0 (check net_upward_force first)
  double stiffness_for_equilibrium(double w_eq, double fluid_density) const;
  /// @brief Buoyancy in a fluid of `fluid_density` plus the weight, upward
  /// component [N/m].
  double net_upward_force(double fluid_density) const;
  /// @brief Throws std::invalid_argument naming the field.
  void validate() const;
  std::string describe() const;
};

/// @brief State and time discretisation of the rigid pipe. A free component
/// follows Eq. (9):
///     M dv/dt = W + F_fluid - K w,   dw/dt = v,
/// with backward Euler (first step, or order 1) or variable-step BDF2; a
/// prescribed component follows its velocity table exactly (its
/// displacement is the exact integral of the piecewise-linear v(t)), and
/// takes no spring: its fluid force is an output.
/// The pipe does not solve anything itself: it hands the flow solver the
/// linear law relating its new velocity to the fluid force
/// (PipeVelocityLaw) and updates its state from the velocity found.
class RigidPipe
{
public:
  /// @param[in] motion policy per component (a half tank prescribes x at rest)
  /// @param[in] displacement, velocity initial state (prescribed components
  /// take their table's velocity at t = 0)
  RigidPipe(const RigidPipeParameters& parameters,
            const PipeMotionParameters& motion,
            std::array<double, 2> displacement, std::array<double, 2> velocity);

  /// @brief The law G v_new - F_fluid = load of a step of size dt.
  PipeVelocityLaw velocity_law(double dt) const;
  /// @brief Displacement at the end of a step of size dt with velocity v_new.
  std::array<double, 2> displacement_after(double dt,
                                           std::array<double, 2> v_new) const;
  /// @brief Velocity after dt of the prescribed components (0 for free ones).
  std::array<double, 2> prescribed_velocity(double dt) const;
  /// @brief Explicit prediction of the displacement after dt (Taylor
  /// extrapolation of the last steps for free components, exact for
  /// prescribed ones; the mesh is moved there and the step's error estimate
  /// is the distance of the implicit result to it).
  std::array<double, 2> predicted_displacement(double dt) const;
  /// @brief Explicit prediction of the velocity after dt (linear
  /// extrapolation of the last two velocities).
  std::array<double, 2> predicted_velocity(double dt) const;
  /// @brief Estimated local time-discretisation error of a step [m].
  double error_estimate(double dt, std::array<double, 2> w_new) const;
  /// @brief Accept a step: w, v advance; history shifts.
  /// @param[in] t_new the time reached, when it is a target the step landed
  /// on (a velocity-table time, the end): the clock is set to it exactly
  /// instead of accumulating t + dt (NaN: t + dt)
  void accept(double dt, std::array<double, 2> v_new,
              double t_new = std::numeric_limits<double>::quiet_NaN());

  /// @brief Accept a step whose end state was found elsewhere (the pipe is
  /// a station of a beam, issue 23): w, v at t + dt; history shifts.
  void impose(double dt, std::array<double, 2> w_new, std::array<double, 2> v_new);

  /// Time-integration order used for the next step (1 until a history exists).
  int order() const { return (_max_order >= 2 and _has_previous) ? 2 : 1; }
  /// Highest order (1 = backward Euler, 2 = BDF2).
  void set_max_order(int order) { _max_order = order; }

  const std::array<double, 2>& displacement() const { return _w; }
  const std::array<double, 2>& velocity() const { return _v; }
  /// Time of the state [s].
  double time() const { return _t; }
  /// F_struct = -K w [N/m] on free components (0 on prescribed ones).
  std::array<double, 2> structural_force() const;
  /// Equilibrium displacement under weight and a constant force F_other
  /// (e.g. buoyancy) only: w = (W + F_other)/K ('no-soil equilibrium') [m].
  std::array<double, 2> static_equilibrium(std::array<double, 2> F_other) const;
  const RigidPipeParameters& parameters() const { return _p; }
  const PipeMotionParameters& motion() const { return _motion; }
  /// @brief Store the state and the BDF2 history under `prefix`.
  void save_state(io::StateArchive& archive, const std::string& prefix) const;
  /// @brief Continue from a state stored by save_state().
  void load_state(const io::StateArchive& archive, const std::string& prefix);
  /// Components that follow Eq. (9).
  std::array<bool, 2> free() const { return _free; }

private:
  struct Coefficients
  {
    double a1, a2, b; // w_new = a1 w - a2 w_prev + b dt v_new
  };
  Coefficients coefficients(double dt) const;
  RigidPipeParameters _p;
  PipeMotionParameters _motion;
  std::array<bool, 2> _free;
  std::array<double, 2> _w, _v, _w_prev = {0, 0}, _v_prev = {0, 0};
  double _t = 0, _dt_prev = 0;
  bool _has_previous = false;
  int _max_order = 2;
};

} // namespace liquepipe
