# liquepipe — regularised Bingham Stokes flow (paper Eqs. 1–3, 8 without
# inertia), 2D plane strain, Taylor–Hood P2/P1 on curved (P2-geometry)
# triangles. SI units.
#
# Stress (paper Eq. 2, with pressure p = -mean stress): sigma = -p I + s,
# Eq. (3): s = tau_y e/|e| + 2 eta e  where |e| = sqrt(1/2 e:e), e = sym grad u.
# With the shear rate gamma_dot = 2|e| = sqrt(2 e:e) this is s = 2 mu e with
#     mu = eta + tau_y / gamma_dot,
# which in simple shear gives back Eq. (1): tau = tau_y + eta gamma_dot.
# The singular tau_y/gamma_dot is regularised (selectable, Constant `law`):
#     0  Papanastasiou (1987): tau_y (1 - exp(-m gamma_dot)) / gamma_dot
#     1  simple:               tau_y / (gamma_dot + epsilon)
#     2  sqrt (Bercovier & Engelman 1980): tau_y / sqrt(gamma_dot^2 + epsilon^2)
# Inertia is dropped: for the scenes of the paper Re = rho U D / eta < 1e-2
# (U < 0.1 m/s, D < 0.2 m, eta > 300 Pa s), see demos/drag/README.md.
from ufl import (Coefficient, Constant, FacetNormal, FiniteElement,
                 FunctionSpace, Identity, Measure, Mesh, MixedElement,
                 TestFunction, TestFunctions, TrialFunction, VectorElement,
                 action, as_tensor, as_vector, conditional, derivative, div, eq, exp,
                 grad, gt, inner, max_value, replace, split, sqrt, sym,
                 triangle)

coordinate_element = VectorElement("Lagrange", triangle, 2)
mesh = Mesh(coordinate_element)

P2 = VectorElement("Lagrange", triangle, 2)
P1 = FiniteElement("Lagrange", triangle, 1)
TH = MixedElement([P2, P1])

W = FunctionSpace(mesh, TH)
S = FunctionSpace(mesh, P1)
w = Coefficient(W)           # (u [m/s], p [Pa]) at the current Newton iterate
u, p = split(w)
w_test = TestFunction(W)
v, q = split(w_test)
dw = TrialFunction(W)

viscosity = Coefficient(S)      # eta(x) [Pa s], Eq. (5)
yield_stress = Coefficient(S)   # tau_y(x) [Pa], Eq. (4)

density = Constant(mesh)              # rho [kg/m^3]
gravity = Constant(mesh, shape=(2,))  # g [m/s^2], e.g. (0, -9.81)
law = Constant(mesh)                  # regularisation, see above
papanastasiou_m = Constant(mesh)      # m [s]
epsilon = Constant(mesh)              # [1/s] for laws 1 and 2
# Keeps gamma_dot > 0 (and its derivative finite) where the fluid is at rest
# exactly, e.g. hydrostatics [1/s]; far below any rate of interest.
strain_rate_floor = Constant(mesh)


def strain_rate(u):
    return sym(grad(u))


def shear_rate(u):
    """gamma_dot = 2 |e| = sqrt(2 e:e) [1/s], floored."""
    e = strain_rate(u)
    return sqrt(2.0 * inner(e, e) + strain_rate_floor**2)


def decay(gd):
    """exp(-m gamma_dot) with the argument floored at -700: below it the
    exponential is < 1e-304 (1 - it is 1 in double precision anyway), and
    glibc's exp takes its slow underflow path there (1.3 % of a pipe-3 run
    at m = 1e5 s in perf)."""
    return exp(max_value(-papanastasiou_m * gd, -700.0))


def plastic_viscosity(gd):
    """Regularised tau_y / gamma_dot [Pa s]."""
    papanastasiou = yield_stress * (1.0 - decay(gd)) / gd
    simple = yield_stress / (gd + epsilon)
    root = yield_stress / sqrt(gd**2 + epsilon**2)
    return conditional(eq(law, 0.0), papanastasiou,
                       conditional(eq(law, 1.0), simple, root))


gamma_dot = shear_rate(u)
effective_viscosity = viscosity + plastic_viscosity(gamma_dot)
deviatoric_stress = 2.0 * effective_viscosity * strain_rate(u)

# Residual (momentum tested with v, incompressibility with q) and its exact
# Jacobian. Quadrature degree 4: P2 gradients are P1, times the nonlinear
# viscosity on curved cells.
dxq = Measure("dx", domain=mesh, metadata={"quadrature_degree": 4})
F = (inner(deviatoric_stress, strain_rate(v)) - p * div(v) - q * div(u)
     - density * inner(gravity, v)) * dxq
J = derivative(F, w, dw)

# Rigid-body coupling (the pipe velocity as an unknown of Newton, see
# BinghamStokes::solve_coupled): rigid_mode is the W-function equal to a unit
# translation e_i at the pipe's velocity dofs and zero elsewhere, so that
#   rigid_column = J rigid_mode    (Jacobian column of the pipe velocity U_i)
#   rigid_row    = J^T rigid_mode  (derivative of the reaction F(w; rigid_mode),
#                                   i.e. of the fluid force on the pipe)
rigid_mode = Coefficient(W)
rigid_column = action(J, rigid_mode)
rigid_row = derivative(replace(F, {w_test: rigid_mode}), w, w_test)

# Force on the pipe by the fluid as a traction integral: F = -int sigma n ds
# with n the outward normal of the fluid (pointing into the pipe); the pipe
# boundary carries facet tag 4 (meshing::BoundaryTag::pipe).
n = FacetNormal(mesh)
ds_pipe = Measure("ds", domain=mesh, subdomain_id=4,
                  metadata={"quadrature_degree": 6})
sigma = -p * Identity(2) + deviatoric_stress
traction = -sigma * n
traction_x = traction[0] * ds_pipe
traction_y = traction[1] * ds_pipe

# Dissipation rate [W/m]: the work rate of the drag, F_drag U (a check).
dissipation = inner(deviatoric_stress, strain_rate(u)) * dxq

# Cell fields for output: shear rate, effective viscosity, and the yielded
# indicator |s| > tau_y (Eq. 3: |s| = mu gamma_dot in this notation).
midpoint = [[1.0 / 3.0, 1.0 / 3.0]]
yielded = conditional(gt(effective_viscosity * gamma_dot, yield_stress), 1.0, 0.0)

# ---------------------------------------------------------------------------
# Mixed (velocity, pressure, plastic stress) formulation, after Aposporidis,
# Haber, Olshanskii & Veneziani (2011): the plastic stress is an unknown,
# s = 2 eta e + tau_y L, and the regularised law becomes the constraint
#     L g(gamma_dot) - 2 e h(gamma_dot) = 0    (tested with DG1 tensors),
# Papanastasiou: g = gamma_dot/(1 - exp(-m gamma_dot)), h = 1; simple:
# g = gamma_dot + epsilon, h = 1; sqrt: g = sqrt(gamma_dot^2 + epsilon^2),
# h = 1. Newton on the mixed system linearises around an L that is not tied
# to the current strain rate, and converges in far fewer iterations at sharp
# regularisation than Newton on the primal form above. L is a symmetric
# tensor stored as 3 DG1 components (L_xx, L_xy, L_yy).
Lel = VectorElement("DG", triangle, 1, dim=3)
THL = MixedElement([P2, P1, Lel])
WL = FunctionSpace(mesh, THL)
z = Coefficient(WL)
uL, pL, lL = split(z)
vL, qL, tL = TestFunctions(WL)
dz = TrialFunction(WL)
L = as_tensor([[lL[0], lL[1]], [lL[1], lL[2]]])
Tt = as_tensor([[tL[0], tL[1]], [tL[1], tL[2]]])
eL = strain_rate(uL)
gdL = shear_rate(uL)
# g >= 1/m or epsilon > 0 keeps the L-block of the Jacobian invertible in
# rigid (unyielded) zones, where gamma_dot -> 0.
g_law = conditional(eq(law, 0.0), gdL / (1.0 - decay(gdL)),
                    conditional(eq(law, 1.0), gdL + epsilon,
                                sqrt(gdL**2 + epsilon**2)))
h_law = 1.0
stress_L = 2.0 * viscosity * eL + yield_stress * L
F_mixed = (inner(stress_L, strain_rate(vL)) - pL * div(vL) - qL * div(uL)
           - density * inner(gravity, vL)
           + inner(L * g_law - 2.0 * eL * h_law, Tt)) * dxq
J_mixed = derivative(F_mixed, z, dz)
sigma_L = -pL * Identity(2) + stress_L
traction_mixed_x = (-sigma_L * n)[0] * ds_pipe
traction_mixed_y = (-sigma_L * n)[1] * ds_pipe
dissipation_mixed = inner(stress_L, eL) * dxq
gamma_dot_mixed = shear_rate(uL)
effective_viscosity_mixed = viscosity + plastic_viscosity(gamma_dot_mixed)
yielded_mixed = conditional(
    gt(effective_viscosity_mixed * gamma_dot_mixed, yield_stress), 1.0, 0.0)
# Initial plastic stress from a velocity field (warm start of the mixed form).
plastic_stress_of_velocity = as_tensor([2.0 * eL[0, 0] * h_law / g_law,
                                        2.0 * eL[0, 1] * h_law / g_law,
                                        2.0 * eL[1, 1] * h_law / g_law])
dg1_points = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]

# ---------------------------------------------------------------------------
# A posteriori error indicator for mesh adaptation (demos/drag/README.md):
# the energy-weighted gap between the discrete deviatoric stress s_h (a
# discontinuous field: P2 gradients jump across element edges) and its
# recovery s* (the lumped L2 projection onto continuous P1 tensors),
#     eta_K^2 = int_K (s_h - s*):(s_h - s*) / (2 mu) dx        [W/m],
# a Zienkiewicz-Zhu estimate of the energy-norm error, i.e. of the error in
# the dissipation rate, which equals F_drag U (the work balance): an
# indicator for the drag. The 1/mu weight switches off the rigid zones,
# where mu ~ tau_y m is huge and the stress is indeterminate, and weights
# the slip layers of the plastic mechanism, where the error sits.
Rel = VectorElement("Lagrange", triangle, 1, dim=3)
R = FunctionSpace(mesh, Rel)
r_test = TestFunction(R)
s_vec = as_vector([deviatoric_stress[0, 0], deviatoric_stress[0, 1],
                   deviatoric_stress[1, 1]])
recovery_numerator = inner(s_vec, r_test) * dxq
recovery_mass = inner(as_vector([1.0, 1.0, 1.0]), r_test) * dxq
recovered = Coefficient(R)   # s* components (xx, xy, yy) [Pa]
s_star = as_tensor([[recovered[0], recovered[1]], [recovered[1], recovered[2]]])
Z = FunctionSpace(mesh, FiniteElement("DG", triangle, 0))
z_test = TestFunction(Z)
stress_gap = deviatoric_stress - s_star
error_indicator = (inner(stress_gap, stress_gap) / (2.0 * effective_viscosity)
                   * z_test * dxq)

# ---------------------------------------------------------------------------
# Primal-dual Newton (after Chan, Golub & Mulet 1999 for total variation;
# the condensed form of the mixed Newton above with the dual variable kept
# pointwise): the plastic stress is tau_y L with L = 2 e / g(gamma_dot),
# g from the regularisation law (g_law above, here of the primal u). Newton
# on the pair (u, L) linearises L = 2 e/g around a *carried* dual L~ (a DG1
# tensor, |L~| <= 1) instead of around 2 e(u_k)/g(u_k):
#     dL = (2 e(du) - L~ g'(gamma_dot) dgamma_dot(du)) / g,
#     dgamma_dot(du) = 2 e:e(du) / gamma_dot.
# Eliminating dL leaves a velocity-pressure system of the primal size with
# the primal residual F: the iteration converges to the same discrete
# solution, and at L~ = 2 e/g the Jacobian is the exact one. Away from the
# solution the rank-one term uses L~, whose update is damped and projected
# onto |L~| <= 1, instead of the direction of the current strain rate: this
# is what keeps the Newton steps bounded for sharp regularisations.
# L~ components (xx, xy, yy), DG1: linear between nodes where |L~| <= 1,
# so |L~| <= 1 at every quadrature point and the Jacobian stays positive on
# the velocity block. (A DG2 dual overshoots the unit ball between its
# nodes; measured: line-search failures and 3x the iterations.)
dual_element = VectorElement("DG", triangle, 1, dim=3)
dual = Coefficient(FunctionSpace(mesh, dual_element))
increment = Coefficient(W)                     # the Newton increment (x <- x - dx)
L_dual = as_tensor([[dual[0], dual[1]], [dual[1], dual[2]]])
e_u = strain_rate(u)


def g_of(gd):
    """g(gamma_dot) with tau_y L = tau_y 2 e / g the regularised plastic stress [1/s]."""
    return conditional(eq(law, 0.0), gd / (1.0 - decay(gd)),
                       conditional(eq(law, 1.0), gd + epsilon,
                                   sqrt(gd**2 + epsilon**2)))


def g_prime(gd):
    """dg/dgamma_dot [-]."""
    E = decay(gd)
    return conditional(eq(law, 0.0),
                       (1.0 - E - papanastasiou_m * gd * E) / (1.0 - E)**2,
                       conditional(eq(law, 1.0), 1.0, gd / sqrt(gd**2 + epsilon**2)))


du_trial, dp_trial = split(dw)
g_u = g_of(gamma_dot)
gp_u = g_prime(gamma_dot)
dL_trial = (2.0 * strain_rate(du_trial)
            - L_dual * gp_u * 2.0 * inner(e_u, strain_rate(du_trial)) / gamma_dot) / g_u
J_primal_dual = (inner(2.0 * viscosity * strain_rate(du_trial) + yield_stress * dL_trial,
                       strain_rate(v))
                 - dp_trial * div(v) - q * div(du_trial)) * dxq
# The dual after a full step u - increment, linearised at u: L~ + dL.
du_newton = -split(increment)[0]
dual_full_step = (2.0 * (e_u + strain_rate(du_newton))
                  - L_dual * gp_u * 2.0 * inner(e_u, strain_rate(du_newton)) / gamma_dot) / g_u
dual_step = as_vector([dual_full_step[0, 0], dual_full_step[0, 1], dual_full_step[1, 1]])
# The consistent dual of a velocity field, 2 e/g (start of the iteration).
dual_consistent = as_vector([2.0 * e_u[0, 0] / g_u, 2.0 * e_u[0, 1] / g_u,
                             2.0 * e_u[1, 1] / g_u])

# The bordered pipe column and row of the primal-dual Jacobian (a coupled
# solve with the carried dual): as rigid_column and rigid_row above, with
# J_primal_dual in place of J (not symmetric: row != column^T).
rigid_column_primal_dual = action(J_primal_dual, rigid_mode)
rigid_row_primal_dual = replace(J_primal_dual, {w_test: rigid_mode, dw: w_test})

forms = [F, J, traction_x, traction_y, dissipation, rigid_column, rigid_row,
         F_mixed, J_mixed, traction_mixed_x, traction_mixed_y, dissipation_mixed,
         recovery_numerator, recovery_mass, error_indicator, J_primal_dual,
         rigid_column_primal_dual, rigid_row_primal_dual]
expressions = [(gamma_dot, midpoint), (effective_viscosity, midpoint),
               (yielded, midpoint),
               (gamma_dot_mixed, midpoint), (effective_viscosity_mixed, midpoint),
               (yielded_mixed, midpoint),
               (plastic_stress_of_velocity, dg1_points),
               (dual_step, dg1_points), (dual_consistent, dg1_points)]
