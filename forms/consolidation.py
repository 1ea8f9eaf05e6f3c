# liquepipe — 1D post-liquefaction re-consolidation (paper Eqs. 10–14).
#
# Unknown: excess pore pressure u_e(z, t) [Pa] on 0 <= z <= H, z = depth below
# the surface (positive downwards). SI units throughout.
#
# Eq. (11)  du_e/dt = (E_oed/gamma_w) d/dz (k du_e/dz)
# Eq. (12)  de/dt   = (1 + e)/E_oed du_e/dt
#
# Dividing Eq. (11) by E_oed and using Eq. (12) gives the conservative form
#
#     d/dt ln(1 + e) = d/dz ( (k/gamma_w) du_e/dz ),
#
# i.e. the rate of natural volumetric strain equals the divergence of the Darcy
# flux. Because E_oed depends on sigma'_v only (Eq. 14), ln(1 + e) is an
# algebraic function of sigma'_v = gamma' z - u_e:
#
#     ln((1 + e)/(1 + e0)) = -(Psi(sigma'_v) - Psi(sigma'_v0)),
#     Psi(s) = int_0^s ds'/E_oed(max(s', sigma_floor)).
#
# Backward Euler applied to this "mixed" form (Celia et al. 1990, for
# Richards' equation) conserves water volume exactly at the discrete level: the
# settlement from the change of e equals the volume expelled through the top
# to the Newton tolerance, whatever the step size. The floor sigma_floor on the
# stress in E_oed is the regularisation of the degenerate start (E_oed -> 0 at
# sigma'_v = 0, Eq. 14); the driver documents its default.
import numpy
from ufl import (Coefficient, Constant, FiniteElement, SpatialCoordinate,
                 TestFunction, TrialFunction, conditional, derivative,
                 dx, eq, exp, grad, inner, interval, le, ln, lt, max_value)

cell = interval
element = FiniteElement("Lagrange", cell, 1)

v = TestFunction(element)
du = TrialFunction(element)

u = Coefficient(element)           # u_e at t_{n+1} [Pa]
u_previous = Coefficient(element)  # u_e at t_n [Pa]
u_initial = Coefficient(element)   # u_e at t = 0 [Pa]

# Compliance integral Psi at the nodes of the last accepted step and of t = 0
# (the storage term is integrated with the nodal rule, so nodal values are
# exact there; this keeps the costly power laws out of the Newton loop).
psi_previous = Coefficient(element)
psi_initial = Coefficient(element)

dt = Constant(cell)                # time step [s]
gamma_sat = Constant(cell)         # saturated unit weight of the soil [N/m^3]
gamma_w = Constant(cell)           # unit weight of pore water [N/m^3]
e_initial = Constant(cell)         # void ratio at t = 0 [-]

# Permeability law: 0 = Eq. (13) (Adamidis & Madabhushi 2016), 1 = constant.
permeability_law = Constant(cell)
C_T = Constant(cell)                   # Eq. (13) [m/s]
permeability_constant = Constant(cell) # [m/s], law 1 only

# Stiffness, Eq. (14) (Janbu 1963 / Muir Wood 2009). A constant stiffness E is
# the case alpha = 0, chi = E/sigma_ref, set by the C++ parameter struct, which
# also precomputes the constant factors below (once, not per quadrature point).
chi = Constant(cell)           # [-]
alpha = Constant(cell)         # [-]
sigma_ref = Constant(cell)     # [Pa]
sigma_floor = Constant(cell)   # [Pa] regularisation of the degenerate start
compliance_floor = Constant(cell)        # 1/E_oed(sigma_floor) [1/Pa]
compliance_coefficient = Constant(cell)  # sigma_ref^(alpha-1)/chi [Pa^(alpha-1)]
floor_power = Constant(cell)             # sigma_floor^(1-alpha)
inverse_one_minus_alpha = Constant(cell) # 1/(1-alpha), 0 when alpha = 1
log_branch = Constant(cell)              # 1 when alpha = 1: Psi has a log

z = SpatialCoordinate(cell)[0]

# Storage terms use the nodal (trapezoidal) rule: a lumped, diagonal storage
# matrix makes the scheme monotone (u_e never rises above its initial value or
# drops below zero at the steep consolidation front, where a consistent mass
# matrix overshoots), and the settlement functional uses the same rule, so the
# discrete water balance holds to the Newton tolerance. (ffcx 0.5's "vertex"
# scheme is broken on intervals, hence the explicit custom rule.)
dx_nodal = dx(metadata={"quadrature_rule": "custom",
                        "quadrature_points": numpy.array([[0.0], [1.0]]),
                        "quadrature_weights": numpy.array([0.5, 0.5])})
# Diffusion term: 2-point Gauss (k varies smoothly within a cell).
dxq = dx(metadata={"quadrature_degree": 3})
gamma_buoyant = gamma_sat - gamma_w


def sigma_v_eff_of(ue):
    """Vertical effective stress [Pa]; total stress is constant in time."""
    return gamma_buoyant * z - ue


def oedometer_stiffness_of(s):
    """Eq. (14) with the stress floored at sigma_floor [Pa]."""
    return chi * sigma_ref * (max_value(s, sigma_floor) / sigma_ref)**alpha


def compliance_integral_of(s):
    """Psi(s) = int_0^s ds'/E_oed(max(s', floor)) [-]: natural strain."""
    s_m = max_value(s, sigma_floor)
    power_part = conditional(eq(log_branch, 1.0), ln(s_m / sigma_floor),
                             (s_m**(1.0 - alpha) - floor_power)
                             * inverse_one_minus_alpha)
    return conditional(le(s, sigma_floor), s * compliance_floor,
                       sigma_floor * compliance_floor
                       + compliance_coefficient * power_part)


def void_ratio_of(ue):
    """Eq. (12) integrated in closed form at fixed depth [-]."""
    return (1.0 + e_initial) * exp(
        -(compliance_integral_of(sigma_v_eff_of(ue)) - psi_initial)) - 1.0


def permeability_of(ue):
    """Eq. (13), with sigma'_v in kPa inside the exponential [m/s]."""
    s_kPa = max_value(sigma_v_eff_of(ue), 0.0) / 1000.0
    factor = 1.0 + 0.2 * exp(-100.0 * s_kPa)
    e = void_ratio_of(ue)
    k13 = C_T * e**3 / (1.0 + e) * factor
    return conditional(eq(permeability_law, 1.0), permeability_constant, k13)


sigma_v_eff = sigma_v_eff_of(u)
permeability = permeability_of(u)
compliance_integral = compliance_integral_of(sigma_v_eff)

# Residual of the backward-Euler step and its exact Jacobian.
F = ((psi_previous - compliance_integral) / dt * v * dx_nodal
     + permeability / gamma_w * inner(grad(u), grad(v)) * dxq)
J = derivative(F, u, du)

# Functionals [m]: settlement as the integral of the natural volumetric strain
# ln((1+e0)/(1+e)) (consistent with Eq. 12), its small-strain counterpart
# (e0 - e)/(1 + e0), and [Pa m] the integral of u_e (degree of dissipation).
settlement = (compliance_integral - psi_initial) * dx_nodal
settlement_small_strain = (e_initial - void_ratio_of(u)) / (1.0 + e_initial) * dx_nodal
excess_pore_pressure_integral = u * dx_nodal

# Nodal fields for output (P1 interpolation points: the two vertices).
vertices = [[0.0], [1.0]]
void_ratio = void_ratio_of(u)
oedometer_stiffness = oedometer_stiffness_of(sigma_v_eff)

forms = [F, J, settlement, settlement_small_strain,
         excess_pore_pressure_integral]
expressions = [(compliance_integral, vertices),
               (sigma_v_eff, vertices), (void_ratio, vertices),
               (permeability, vertices), (oedometer_stiffness, vertices)]
