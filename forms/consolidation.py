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
from ufl import (FiniteElement, SpatialCoordinate, TestFunction, TrialFunction,
                 derivative, dx, grad, inner, interval)

from consolidation_laws import ConsolidationLaws

cell = interval
element = FiniteElement("Lagrange", cell, 1)

v = TestFunction(element)
du = TrialFunction(element)

# Depth z below the surface is the 1D coordinate.
z = SpatialCoordinate(cell)[0]
laws = ConsolidationLaws(cell, element, z)
# The names the C++ binds (coefficients and constants, Eqs. 12-14: see
# forms/consolidation_laws.py).
u, u_previous, u_initial = laws.u, laws.u_previous, laws.u_initial
psi_previous, psi_initial = laws.psi_previous, laws.psi_initial
dt, gamma_sat, gamma_w, e_initial = laws.dt, laws.gamma_sat, laws.gamma_w, laws.e_initial
permeability_law, C_T = laws.permeability_law, laws.C_T
permeability_constant = laws.permeability_constant
chi, alpha, sigma_ref, sigma_floor = laws.chi, laws.alpha, laws.sigma_ref, laws.sigma_floor
compliance_floor, compliance_coefficient = laws.compliance_floor, laws.compliance_coefficient
floor_power, inverse_one_minus_alpha = laws.floor_power, laws.inverse_one_minus_alpha
log_branch = laws.log_branch
sigma_v_eff_of, oedometer_stiffness_of = laws.sigma_v_eff_of, laws.oedometer_stiffness_of
compliance_integral_of, void_ratio_of = laws.compliance_integral_of, laws.void_ratio_of
permeability_of = laws.permeability_of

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
