#include "flow/FlowSolver.h"

#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <numbers>

#include "flow/AugmentedLagrangian.h"
#include "flow/BinghamStokes.h"
#include "flow/InteriorPoint.h"

namespace liquepipe
{

namespace
{
/// The method table: every name of a method is written here only.
constexpr std::array<FlowMethodTraits, 3> methods = {{
    {FlowMethod::regularized_newton, "regularized_newton", "regularised Newton", "Newton", false},
    {FlowMethod::augmented_lagrangian, "augmented_lagrangian",
     "augmented Lagrangian (ALG2, exact yield)", "ALG2", true},
    {FlowMethod::interior_point, "interior_point",
     "interior point (primal-dual cone program, exact yield)", "interior-point", true},
}};
static_assert(methods[int(FlowMethod::regularized_newton)].method == FlowMethod::regularized_newton
                  and methods[int(FlowMethod::augmented_lagrangian)].method
                          == FlowMethod::augmented_lagrangian
                  and methods[int(FlowMethod::interior_point)].method == FlowMethod::interior_point,
              "the method table is in FlowMethod's order");

void require(bool ok, const std::string& what)
{
  if (!ok)
    throw std::invalid_argument("flow parameters: " + what);
}

const char* name_of(Regularization r)
{
  switch (r)
  {
  case Regularization::papanastasiou:
    return "Papanastasiou";
  case Regularization::simple:
    return "simple";
  default:
    return "sqrt";
  }
}
} // namespace

std::span<const FlowMethodTraits> flow_methods() { return methods; }

const FlowMethodTraits& flow_method_traits(FlowMethod method) { return methods.at(int(method)); }

void RegularizedNewtonParameters::validate() const
{
  require(regularization_parameter > 0,
          "regularization parameter (m or epsilon) must be > 0");
  require(strain_rate_floor > 0, "strain_rate_floor must be > 0");
  require(max_iterations >= 1, "newton_max_iterations must be >= 1");
  require(rtol > 0 and rtol < 1 and stage_rtol > 0 and stage_rtol < 1,
          "Newton tolerances must be in (0, 1)");
  require(continuation_start > 0, "continuation_start must be > 0");
  require(continuation_factor > 1 and continuation_max_factor >= continuation_factor,
          "need 1 < continuation_factor <= continuation_max_factor");
  require(continuation_max_stages >= 1, "continuation_max_stages must be >= 1");
}

void AugmentedLagrangianParameters::validate() const
{
  require(augmentation >= 0 and std::isfinite(augmentation),
          "augmentation must be >= 0 Pa s (0: automatic)");
  require(augmentation_factor > 0 and std::isfinite(augmentation_factor),
          "augmentation_factor must be > 0");
  require(reference_shear_rate > 0 and std::isfinite(reference_shear_rate),
          "reference_shear_rate must be > 0 1/s");
  require(max_iterations >= 1, "max_iterations must be >= 1");
  require(tolerance > 0 and tolerance < 1 and force_tolerance > 0 and force_tolerance < 1,
          "augmented-Lagrangian tolerances must be in (0, 1)");
  require(window >= 1, "the convergence window must be >= 1 iteration");
}

void InteriorPointParameters::validate() const
{
  // (the ranges the scene parser enforces, for callers of the C++ API)
  require(max_iterations >= 1, "interior_point.max_iterations must be >= 1");
  require(tolerance >= 1e-14 and tolerance <= 0.1,
          "interior_point.tolerance must be in [1e-14, 0.1]");
  require(step_to_boundary >= 0.5 and step_to_boundary <= 0.9999,
          "interior_point.step_to_boundary must be in [0.5, 0.9999]");
  require(warm_start_gap >= 0 and warm_start_gap <= 0.5,
          "interior_point.warm_start_gap must be in [0, 0.5]");
  require(centrality_correctors >= 0 and centrality_correctors <= 10,
          "interior_point.centrality_correctors must be in [0, 10]");
  require(reference_shear_rate >= 1e-9 and reference_shear_rate <= 1e6,
          "interior_point.reference_shear_rate must be in [1e-9, 1e6] 1/s");
  require(rigid_tolerance >= 1e-12 and rigid_tolerance <= 0.5,
          "interior_point.rigid_tolerance must be in [1e-12, 0.5]");
}

void FlowParameters::validate() const
{
  require(density >= 0, "density must be >= 0 kg/m^3");
  newton.validate();
  augmented.validate();
  interior_point.validate();
}

bool FlowParameters::symmetric_jacobian() const
{
  if (lu_package != "mumps")
    return false;
  if (method != FlowMethod::regularized_newton)
    return true;
  return newton.formulation == Formulation::primal
         and newton.linearization == Linearization::newton;
}

std::string RegularizedNewtonParameters::describe() const
{
  std::ostringstream s;
  s << "  formulation: "
    << (formulation == Formulation::mixed ? "mixed (u, p, plastic stress)" : "primal (u, p)")
    << ", linearisation "
    << (linearization == Linearization::primal_dual
            ? "primal-dual (carried plastic-stress direction)"
        : linearization == Linearization::automatic
            ? "auto (primal-dual after a mesh change, else exact Newton)"
            : "exact Newton")
    << "\n  regularisation: " << name_of(regularization) << ", "
    << (regularization == Regularization::papanastasiou ? "m = " : "epsilon = ")
    << regularization_parameter
    << (regularization == Regularization::papanastasiou ? " s" : " 1/s") << "\n"
    << "  Newton: rtol " << rtol << " (stages " << stage_rtol << "), max " << max_iterations
    << " iterations, line search " << (line_search ? "on" : "off") << ", chord iterations "
    << (chord_switch > 0 ? "on" : "off");
  if (chord_switch > 0)
    s << " (below |du|/|u| = " << chord_switch << ", while each increment is <= "
      << chord_contraction << " x the last)";
  s << "\n"
    << "  continuation: " << (continuation ? "on" : "off") << ", start " << continuation_start
    << " x nominal rate, factor " << continuation_factor << " (max " << continuation_max_factor
    << ")";
  return s.str();
}

std::string AugmentedLagrangianParameters::describe() const
{
  std::ostringstream s;
  s << "  augmented Lagrangian: r = ";
  if (augmentation > 0)
    s << augmentation << " Pa s";
  else
    s << augmentation_factor << " (eta + tau_y/gamma_ref)";
  s << ", tolerance " << tolerance << " gamma_ref (gamma_ref = |U|/D or "
    << reference_shear_rate << " 1/s), force " << force_tolerance << " over " << window
    << " iterations, max " << max_iterations << ", acceleration "
    << (accelerate ? "fast ADMM with restart" : "off");
  return s.str();
}

std::string InteriorPointParameters::describe() const
{
  std::ostringstream s;
  s << "  interior point: Mehrotra predictor-corrector + " << centrality_correctors
    << " centrality corrector(s), gap tolerance " << tolerance << " x the dissipation, max "
    << max_iterations << " iterations, step to the boundary " << step_to_boundary
    << ", warm starts "
    << (warm_start == WarmStart::on    ? "on"
        : warm_start == WarmStart::off ? "off"
                                       : "auto");
  if (warm_start != WarmStart::off and warm_start_gap > 0)
    s << ", resumed from the iterate at gap " << warm_start_gap << " x the dissipation";
  s << ", rigid below " << rigid_tolerance << " x the reference shear rate "
    << reference_shear_rate << " 1/s";
  return s.str();
}

std::string FlowParameters::describe() const
{
  std::ostringstream s;
  s << "Bingham flow parameters (SI):\n"
    << "  method: " << flow_method_traits(method).name << "\n"
    << "  rho = " << density << " kg/m3, g = (" << gravity[0] << ", " << gravity[1]
    << ") m/s2\n"
    << "  surface: "
    << (surface == SurfaceCondition::rigid_lid ? "rigid lid (u_y = 0, shear-free)"
                                                : "traction-free")
    << "\n"
    << newton.describe() << "\n"
    << "  linear solver: " << (symmetric_jacobian() ? "LDL^T" : "LU") << " (" << lu_package
    << ")" << (newton.reuse_factorization ? ", lagged as GMRES preconditioner" : "")
    << ", PETSc prefix flow_";
  if (method == FlowMethod::augmented_lagrangian)
    s << "\n" << augmented.describe();
  if (method == FlowMethod::interior_point)
    s << "\n" << interior_point.describe();
  return s.str();
}

std::invalid_argument FlowSolver::guess_from_other_method(const FlowSolver& other) const
{
  return std::invalid_argument("initial_guess_from: the " + std::string(name())
                               + " solver takes no initial guess from another method's flow ("
                               + std::string(other.name()) + ")");
}

std::array<double, 2> hydrostatic_force(double density, double diameter,
                                        std::array<double, 2> gravity)
{
  const double area = std::numbers::pi * diameter * diameter / 4;
  return {-density * area * gravity[0], -density * area * gravity[1]};
}

void check_velocity_law(const PipeVelocityLaw& law, bool half_domain)
{
  if (half_domain and law.free[0])
    throw std::invalid_argument(
        "the half tank only allows vertical pipe motion (U_x is not free)");
  for (int i = 0; i < 2; ++i)
    if (law.free[i] and !(law.stiffness[i] >= 0 and std::isfinite(law.load[i])))
      throw std::invalid_argument("pipe velocity law: stiffness must be >= 0 "
                                  "and the load finite");
}

std::unique_ptr<FlowSolver> make_flow_solver(const meshing::Domain& domain,
                                             const FlowParameters& parameters)
{
  if (parameters.method == FlowMethod::augmented_lagrangian)
    return std::make_unique<AugmentedLagrangian>(domain, parameters);
  if (parameters.method == FlowMethod::interior_point)
    return std::make_unique<InteriorPoint>(domain, parameters);
  return std::make_unique<BinghamStokes>(domain, parameters);
}

} // namespace liquepipe
