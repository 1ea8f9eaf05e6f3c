# liquepipe — exact-yield Bingham Stokes flow in 3D by the augmented
# Lagrangian method ALG2 (paper Eqs. 1–3, 8 without inertia; issue 38): the
# tetrahedral twin of augmented_lagrangian.py, Taylor–Hood P2/P1 on curved
# (P2-geometry) tetrahedra. SI units.
#
# The method and its notation are those of augmented_lagrangian.py: the
# split strain rate d and the multiplier lam (the deviatoric stress at
# convergence) live at the points of the degree-2 quadrature rule (basix's
# default on the tetrahedron, Xiao–Gimbutas: 4 points, weights 1/24), every
# integral that couples them to u uses that rule, and they reach the forms
# as DG1 fields that take the point values (a linear function on a
# tetrahedron is fixed by 4 points). Symmetric tensors are stored as
# (xx, yy, zz, xy, xz, yz).
#  (a) Stokes with viscosity r (a constant operator: factorised or
#      preconditioned once per mesh and r):
#      int 2r e(u):e(v) - p div v - q div u = int rho g.v - (lam - 2r d):e(v)
#  (b) d pointwise from the trial stress theta = lam + 2r e(u):
#      gamma_dot(d) = max(|theta| - tau_y, 0)/(eta + r), d = theta gd/(2|theta|)
#  (c) lam <- lam + 2r (e(u) - d).
from math import sqrt as msqrt

from ufl import (Coefficient, Constant, FiniteElement, FunctionSpace, Measure,
                 Mesh, MixedElement, TestFunction, TrialFunction, VectorElement,
                 as_tensor, as_vector, derivative, div, grad, inner, replace,
                 split, sqrt, sym, tetrahedron)

coordinate_element = VectorElement("Lagrange", tetrahedron, 2)
mesh = Mesh(coordinate_element)

P2 = VectorElement("Lagrange", tetrahedron, 2)
P1 = FiniteElement("Lagrange", tetrahedron, 1)
W = FunctionSpace(mesh, MixedElement([P2, P1]))
S = FunctionSpace(mesh, P1)
T6 = FunctionSpace(mesh, VectorElement("DG", tetrahedron, 1, dim=6))

w = Coefficient(W)                 # (u [m/s], p [Pa])
u, p = split(w)
w_test = TestFunction(W)
v, q = split(w_test)
dw = TrialFunction(W)
du, dp = split(dw)
strain = Coefficient(T6)           # d [1/s]
multiplier = Coefficient(T6)       # lam [Pa]
viscosity = Coefficient(S)         # eta(x) [Pa s], Eq. (5)
yield_stress = Coefficient(S)      # tau_y(x) [Pa], Eq. (4)

density = Constant(mesh)              # rho [kg/m^3]
gravity = Constant(mesh, shape=(3,))  # g [m/s^2]
augmentation = Constant(mesh)         # r [Pa s]


def tensor(c):
    return as_tensor([[c[0], c[3], c[4]], [c[3], c[1], c[5]], [c[4], c[5], c[2]]])


def e(u):
    return sym(grad(u))


d = tensor(strain)
lam = tensor(multiplier)
dxq = Measure("dx", domain=mesh, metadata={"quadrature_degree": 4})
dxs = Measure("dx", domain=mesh, metadata={"quadrature_degree": 2})
a_, b_ = (5.0 + 3.0 * msqrt(5.0)) / 20.0, (5.0 - msqrt(5.0)) / 20.0
strain_points = [[a_, b_, b_], [b_, a_, b_], [b_, b_, a_], [b_, b_, b_]]


def stokes_step(dx_s, dx_q):
    return (inner(lam + 2.0 * augmentation * (e(u) - d), e(v)) * dx_s
            + (- p * div(v) - q * div(u) - density * inner(gravity, v)) * dx_q)


# (a) as a residual in w (linear; its Jacobian is the Stokes operator with
# viscosity r, symmetric).
F = stokes_step(dxs, dxq)
J = derivative(F, w, dw)
# The iterative solver's preconditioning matrix: the velocity block and
# -(1/r) M_p (the Schur complement of a constant viscosity r: spectrally
# equivalent, whatever the Bingham number).
J_precond = (2.0 * augmentation * inner(e(du), e(v)) * dxs
             - (1.0 / augmentation) * dp * q * dxq)

# The force on the pipe as a reaction (bingham_stokes3d.py), integrated
# over the cells that touch the pipe only (subdomain 1): the rigid mode is
# zero elsewhere.
rigid_mode = Coefficient(W)
reaction = replace(stokes_step(dxs(1), dxq(1)), {w_test: rigid_mode})

# The dissipation rate of the split strain rate [W] and the power of
# gravity on the flow [W]: at convergence dissipation = F U + gravity power.
gd_d = sqrt(2.0 * inner(d, d))
dissipation = (yield_stress * gd_d + viscosity * gd_d**2) * dxs
gravity_power = density * inner(gravity, u) * dxq

forms = [F, J, J_precond, reaction, dissipation, gravity_power]
eu = e(u)
strain_rate_at_points = as_vector([eu[0, 0], eu[1, 1], eu[2, 2], eu[0, 1], eu[0, 2], eu[1, 2]])
rheology_at_points = as_vector([yield_stress, viscosity])
expressions = [(strain_rate_at_points, strain_points),
               (rheology_at_points, strain_points)]
