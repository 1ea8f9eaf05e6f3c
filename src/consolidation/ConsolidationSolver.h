// liquepipe — what the column (1D) and the plane (2D) re-consolidation have
// in common: Eqs. (11)-(12) in conservative mixed form on a P1 space,
// backward Euler with adaptive steps, Newton with the exact UFL Jacobian.
#pragma once

#include "consolidation/ConsolidationParameters.h"

#include "common/dolfinx_fwd.h"

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <mpi.h>

struct ufcx_expression;
struct ufcx_function_space;

namespace liquepipe
{
class NewtonSystem;
namespace io
{
class StateArchive;
}

/// @brief The values of the form constants of Eqs. (12)-(14) for `soil`, by
/// their UFL names (forms/consolidation_laws.py; dt excluded): the
/// parameters and the constant factors precomputed from them.
std::map<std::string, double> law_values(const ConsolidationParameters& soil);

/// @brief The compliance integral of Eq. (12) with Eq. (14), Psi(s) = int_0^s
/// ds'/E_oed(max(s', floor)) (the natural volumetric strain of loading from 0
/// to s [-]), and its inverse, in closed form: the law that
/// forms/consolidation_laws.py compiles, for the C++ side of a state
/// transfer (tests/test_plane_consolidation.cpp compares the two).
class CompressionCurve
{
public:
  explicit CompressionCurve(const ConsolidationParameters& soil);
  /// Psi(s) [-] for a vertical effective stress s [Pa] (linear below the floor).
  double strain(double s) const;
  /// The stress s [Pa] with Psi(s) = psi (strictly increasing; for alpha > 1
  /// Psi is bounded: a psi at or above its bound gives the largest finite s).
  double stress(double psi) const;

private:
  double _floor, _compliance_floor, _coefficient, _floor_power, _one_minus_alpha;
  bool _log_branch;
};

/// @brief The time integration shared by Reconsolidation1D and
/// PlaneConsolidation. A derived class builds its mesh, space and forms
/// (with law_constants() and the coefficients u, psi_previous,
/// psi_initial), calls set_up(), and is told of every accepted step
/// (step_accepted()).
class ConsolidationSolver
{
public:
  virtual ~ConsolidationSolver();
  ConsolidationSolver(const ConsolidationSolver&) = delete;
  ConsolidationSolver& operator=(const ConsolidationSolver&) = delete;

  /// @brief Advance the solution to time `t` [s] with adaptive backward Euler
  /// steps; `t` is hit exactly. Collective on the communicator.
  /// @pre t >= time()
  /// @throws ConsolidationError if the steps cannot be completed.
  AdvanceStats advance_to(double t);

  /// @brief Take one accepted adaptive step, never past `t` (lands on it
  /// exactly when it is reached). Collective.
  /// @pre t > time()
  AdvanceStats advance_one_step(double t);

  /// Current time [s].
  double time() const { return _time; }

  /// Relative tolerance of fully_reconsolidated().
  static constexpr double reconsolidated_tolerance = 1e-6;
  /// @brief True once the soil has fully re-consolidated: U >= 1 - 1e-6 and
  /// max |u_e| <= 1e-6 max u_e(t = 0) (of gamma' H without an initial excess
  /// pore pressure). From then on u_e, and with it p', the void ratio and
  /// the settlement, change by less than that: the state is final.
  /// Collective.
  virtual bool fully_reconsolidated() const = 0;
  /// @brief Move the clock to t without stepping: the state is final.
  /// @pre fully_reconsolidated() and t >= time()
  void hold_until(double t);
  /// @brief Advance to `t` while the soil re-consolidates, then hold it
  /// there (a time far beyond the re-consolidation costs nothing); a soil
  /// still re-consolidating after `max_steps` steps is refused (a
  /// ConsolidationError naming `what`, the key that asked for t), rather
  /// than stepped for minutes. `after_step` is called after every step (a
  /// signal check: it may throw). Collective.
  AdvanceStats advance_or_hold(double t, const std::string& what, int max_steps = 50000,
                               const std::function<void()>& after_step = {});

  /// @brief The state was moved to other nodes (carried with the sand, or
  /// interpolated onto a regenerated mesh). Its interpolation noise (a few
  /// Pa at element scale) decays within the next step, as the exact solution
  /// would; a predictor-based local-error estimate would read that decay as
  /// an error and cut the steps to a small fraction of the flow step (tens
  /// of them per flow step: demos/plane_consolidation/README.md, "Time steps
  /// after a transport"). So the next two steps (the one that damps the
  /// noise, and the one whose predictor would extrapolate it) are not
  /// measured: they keep the last measured step size (no growth; the change
  /// per step is still capped), and the estimate resumes after them.
  void restart_error_control() { _unmeasured_steps = 2; }

  /// The parameters the solver was built with.
  const ConsolidationParameters& parameters() const { return _p; }
  /// Number of unknowns (nodes).
  std::int64_t num_dofs() const;
  /// The mesh the excess pore pressure lives on.
  std::shared_ptr<dolfinx::mesh::Mesh> mesh() const { return _mesh; }
  /// u_e as a dolfinx function (P1) [Pa].
  std::shared_ptr<dolfinx::fem::Function<double>> excess_pore_pressure_function() const
  {
    return _u;
  }
  /// Largest u_e [Pa] (collective).
  virtual double max_excess_pore_pressure() const = 0;

  /// Wall time spent in the Newton iterations so far [s] (reported, never
  /// used for decisions).
  struct Timings
  {
    double assembly = 0;     ///< residual and Jacobian (the constitutive laws at every point)
    double linear_solve = 0; ///< LU factorisation and solve
  };
  const Timings& timings() const { return _timings; }

protected:
  using Coefficients
      = std::map<std::string, std::shared_ptr<const dolfinx::fem::Function<double>>>;
  using Constants = std::map<std::string, std::shared_ptr<const dolfinx::fem::Constant<double>>>;

  ConsolidationSolver(MPI_Comm comm, const ConsolidationParameters& parameters);

  /// @brief The space's functions (u, its history, psi) on `V` (psi on
  /// `psi_space` if given: per cell, where soil zones meet at a node).
  void create_functions(std::shared_ptr<dolfinx::fem::FunctionSpace> V,
                        std::shared_ptr<dolfinx::fem::FunctionSpace> psi_space = nullptr);
  /// The form constants of Eqs. (12)-(14) by their UFL names
  /// (forms/consolidation_laws.py), and dt.
  Constants law_constants();
  /// u, u_initial, psi_previous, psi_initial by their UFL names.
  Coefficients law_coefficients() const;
  /// @brief With u = u_initial set and the forms built: u_e = 0 at the
  /// `drained` dofs (local indices), the Newton system, and psi at t = 0
  /// from the compiled compliance integral.
  void set_up(std::shared_ptr<const dolfinx::fem::Form<double>> F,
              std::shared_ptr<const dolfinx::fem::Form<double>> J,
              const std::vector<std::int32_t>& drained, const ufcx_expression& psi,
              const Coefficients& coefficients, const Constants& constants);
  /// @brief Fields filled by compiled expressions (the output fields).
  void add_output_field(const ufcx_expression& expression, const char* name,
                        const Coefficients& coefficients, const Constants& constants);
  /// Refresh the output fields from their expressions.
  void update_output_fields();

  /// Told of an accepted step of `dt` before the history moves on (the
  /// residual still holds the step's psi_previous: consistent fluxes).
  virtual void step_accepted(double dt) = 0;

  /// @brief Store / restore the time integration (u, its history, the step
  /// controller), this rank's part, under `prefix`.
  void save_stepping(io::StateArchive& archive, const std::string& prefix) const;
  void load_stepping(const io::StateArchive& archive, const std::string& prefix);
  /// The compliance integral Psi at the nodes for the state `u` (the nodes
  /// where they are now) into `psi`.
  void compliance_integral_of(const dolfinx::fem::Function<double>& u,
                              dolfinx::fem::Function<double>& psi);
  /// Take over the clock and step controller of `other` (the same soil on
  /// another mesh).
  void continue_clock_from(const ConsolidationSolver& other);

  ConsolidationParameters _p;
  MPI_Comm _comm;
  std::shared_ptr<dolfinx::mesh::Mesh> _mesh;
  std::shared_ptr<dolfinx::fem::FunctionSpace> _V;
  std::shared_ptr<dolfinx::fem::Function<double>> _u, _u_previous, _u_initial, _du, _u_older,
      _psi_previous, _psi_initial;
  std::shared_ptr<dolfinx::fem::Constant<double>> _dt;
  std::vector<std::shared_ptr<const dolfinx::fem::DirichletBC<double>>> _bcs;
  std::unique_ptr<NewtonSystem> _system;
  double _time = 0;
  // Output fields and the compiled expressions that fill them.
  std::vector<std::shared_ptr<dolfinx::fem::Function<double>>> _fields;
  std::vector<std::shared_ptr<dolfinx::fem::Expression<double>>> _expressions;

private:
  /// One backward-Euler step of size dt from the current state; returns the
  /// number of Newton iterations, or -1 on failure (state restored).
  int try_step(double dt, double& max_change, double& error_estimate);

  std::shared_ptr<dolfinx::fem::Expression<double>> _psi_expression;
  Timings _timings;
  double _next_dt;
  double _previous_step = 0; // last accepted step [s], 0 before the first
  int _unmeasured_steps = 0; // steps left without a local-error estimate
};

} // namespace liquepipe
