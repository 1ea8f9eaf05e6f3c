# liquepipe — regularised Bingham Stokes flow in 3D (paper Eqs. 1–3, 8
# without inertia), the tetrahedral twin of bingham_stokes.py: Taylor–Hood
# P2/P1 on curved (P2-geometry) tetrahedra. SI units. (issue 38)
#
# sigma = -p I + 2 mu e(u), e = sym grad u, with the effective viscosity
# mu = eta + tau_y / gamma_dot, gamma_dot = sqrt(2 e:e) (the same shear rate
# as in 2D: in simple shear tau = tau_y + eta gamma_dot, Eq. 1), the
# singular tau_y / gamma_dot regularised by Papanastasiou (1987):
#     tau_y (1 - exp(-m gamma_dot)) / gamma_dot.
# Inertia is dropped as in 2D (Re < 1e-2 in the paper's scenes).
from ufl import (Coefficient, Constant, FiniteElement, FunctionSpace, Measure,
                 Mesh, MixedElement, TestFunction, TrialFunction,
                 VectorElement, derivative, div, exp, inner, max_value,
                 replace, split, sqrt, sym, grad, tetrahedron)

coordinate_element = VectorElement("Lagrange", tetrahedron, 2)
mesh = Mesh(coordinate_element)

P2 = VectorElement("Lagrange", tetrahedron, 2)
P1 = FiniteElement("Lagrange", tetrahedron, 1)
W = FunctionSpace(mesh, MixedElement([P2, P1]))
S = FunctionSpace(mesh, P1)

w = Coefficient(W)           # (u [m/s], p [Pa]) at the current Newton iterate
u, p = split(w)
w_test = TestFunction(W)
v, q = split(w_test)
dw = TrialFunction(W)
du, dp = split(dw)

viscosity = Coefficient(S)      # eta(x) [Pa s], Eq. (5)
yield_stress = Coefficient(S)   # tau_y(x) [Pa], Eq. (4)
density = Constant(mesh)               # rho [kg/m^3]
gravity = Constant(mesh, shape=(3,))   # g [m/s^2], e.g. (0, -9.81, 0)
papanastasiou_m = Constant(mesh)       # m [s]; 0 gives the Newtonian fluid eta
# Keeps gamma_dot > 0 where the fluid is at rest exactly [1/s].
strain_rate_floor = Constant(mesh)


def strain_rate(u):
    return sym(grad(u))


gamma_dot = sqrt(2.0 * inner(strain_rate(u), strain_rate(u)) + strain_rate_floor**2)
# exp's argument floored at -700 (bingham_stokes.py says why).
plastic = yield_stress * (1.0 - exp(max_value(-papanastasiou_m * gamma_dot, -700.0))) / gamma_dot
effective_viscosity = viscosity + plastic
deviatoric_stress = 2.0 * effective_viscosity * strain_rate(u)

# Residual and its exact Jacobian (the Hessian of the regularised
# dissipation potential: symmetric). Degree 4 as in 2D.
dxq = Measure("dx", domain=mesh, metadata={"quadrature_degree": 4})
F = (inner(deviatoric_stress, strain_rate(v)) - p * div(v) - q * div(u)
     - density * inner(gravity, v)) * dxq
J = derivative(F, w, dw)

# The iterative solver's preconditioning matrix (flow/SaddlePointSolver.h):
# the Jacobian's velocity block and -(1/mu_eff) M_p, the pressure mass
# matrix weighted by the inverse effective viscosity of the iterate.
J_precond = (derivative(inner(deviatoric_stress, strain_rate(v)) * dxq, w, dw)
             - (1.0 / effective_viscosity) * dp * q * dxq)

# The force on the pipe as a reaction: the residual tested with rigid_mode,
# a W-function equal to a unit translation at (some of) the pipe's velocity
# dofs and zero elsewhere: F(w; rigid_mode) = -(force of the fluid) . e.
# Restricted to the dofs of a slice of the pipe it gives that slice's share
# (the slices' shares add up to the total exactly).
rigid_mode = Coefficient(W)
reaction = replace(F, {w_test: rigid_mode})

# Dissipation rate [W]: the work of the drag, F U (a check).
dissipation = inner(deviatoric_stress, strain_rate(u)) * dxq

forms = [F, J, J_precond, reaction, dissipation]
