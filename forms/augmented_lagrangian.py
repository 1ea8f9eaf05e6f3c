# liquepipe — exact-yield Bingham Stokes flow by the augmented Lagrangian
# method ALG2 (Fortin & Glowinski 1983; Saramito 2016, ch. 3), paper Eqs. 1–3
# and 8 without inertia, 2D plane strain, Taylor–Hood P2/P1 on curved
# triangles. SI units.
#
# Notation of forms/bingham_stokes.py: e = sym grad u, gamma_dot(e) =
# sqrt(2 e:e), |s| = sqrt(s:s/2); Eq. (3) is s = 2 (eta + tau_y/gamma_dot) e
# where yielded and |s| <= tau_y where e = 0. The flow minimises
#     int eta gamma_dot(e(u))^2/2 + tau_y gamma_dot(e(u)) - rho g.u
# over divergence-free u. ALG2 splits d = e(u) with the multiplier lam
# (the deviatoric stress at convergence) and the augmentation r [Pa s]:
#  (a) Stokes with viscosity r (constant operator: factorised once per mesh):
#      int 2r e(u):e(v) - p div v - q div u = int rho g.v - (lam - 2r d):e(v)
#  (b) d pointwise: minimise eta gd^2/2 + tau_y gd - lam:d + r |e(u)-d|^2;
#      with the trial stress theta = lam + 2r e(u),
#      gamma_dot(d) = max(|theta| - tau_y, 0)/(eta + r), d = theta gd/(2|theta|):
#      d = 0 exactly where |theta| <= tau_y (the rigid plugs);
#  (c) lam <- lam + 2r (e(u) - d).
# d and lam live at the points of the 3-point (degree 2) quadrature rule and
# every integral that couples them to u, including the r e(u):e(v) of (a),
# uses that rule: the discrete problem is then the minimisation of the
# Bingham functional integrated by that rule, (b) is exact per point, the
# reaction force is the derivative of that functional, and the dissipation
# identity F U = int tau_y gd + eta gd^2 holds at convergence. (A nodal
# projection with exactly integrated coupling is not a consistent method:
# measured 6.6 % between F U and the dissipation on the plastic limit.) For
# the forms they are passed as the DG1 fields (xx, xy, yy) that take these
# values at the quadrature points (a linear function is fixed by 3 points).
# This file holds (a), e(u), the rheology and x at the points, and the
# dissipation.
from ufl import (Coefficient, Constant, FiniteElement, FunctionSpace, Measure,
                 Mesh, MixedElement, SpatialCoordinate, TestFunction,
                 TrialFunction, VectorElement, as_tensor, as_vector, derivative,
                 div, grad, inner, split, sqrt, sym, triangle)

coordinate_element = VectorElement("Lagrange", triangle, 2)
mesh = Mesh(coordinate_element)

P2 = VectorElement("Lagrange", triangle, 2)
P1 = FiniteElement("Lagrange", triangle, 1)
TH = MixedElement([P2, P1])
W = FunctionSpace(mesh, TH)
S = FunctionSpace(mesh, P1)
T3 = FunctionSpace(mesh, VectorElement("DG", triangle, 1, dim=3))

w = Coefficient(W)                 # (u [m/s], p [Pa])
u, p = split(w)
w_test = TestFunction(W)
v, q = split(w_test)
dw = TrialFunction(W)
strain = Coefficient(T3)           # d (xx, xy, yy) [1/s]
multiplier = Coefficient(T3)       # lam (xx, xy, yy) [Pa]
viscosity = Coefficient(S)         # eta(x) [Pa s], Eq. (5)
yield_stress = Coefficient(S)      # tau_y(x) [Pa], Eq. (4)

density = Constant(mesh)              # rho [kg/m^3]
gravity = Constant(mesh, shape=(2,))  # g [m/s^2]
augmentation = Constant(mesh)         # r [Pa s]


def tensor(c):
    return as_tensor([[c[0], c[1]], [c[1], c[2]]])


def e(u):
    return sym(grad(u))


d = tensor(strain)
lam = tensor(multiplier)
dxq = Measure("dx", domain=mesh, metadata={"quadrature_degree": 4})
# The points of d and lam: basix's default degree-2 rule on the triangle
# (Xiao-Gimbutas, 3 points, weights 1/6), which is what quadrature_degree 2
# selects.
dxs = Measure("dx", domain=mesh, metadata={"quadrature_degree": 2})
strain_points = [[1.0 / 6.0, 1.0 / 6.0], [1.0 / 6.0, 2.0 / 3.0],
                 [2.0 / 3.0, 1.0 / 6.0]]

# (a) as a residual in w (linear; its Jacobian is the constant Stokes
# operator with viscosity r). Its value tested with the pipe's rigid modes is
# minus the force on the pipe (reaction), consistent at every iterate.
F = (inner(lam + 2.0 * augmentation * (e(u) - d), e(v)) * dxs
     + (- p * div(v) - q * div(u) - density * inner(gravity, v)) * dxq)
J = derivative(F, w, dw)

# The dissipation rate of the split strain rate, int tau_y gd + eta gd^2
# [W/m]: at convergence the work rate of the drag F U (a check of the force).
gd_d = sqrt(2.0 * inner(d, d))
dissipation = (yield_stress * gd_d + viscosity * gd_d**2) * dxs

# Power of gravity on the flow [W/m] (the work balance of coupled solves:
# dissipation = power of the pipe on the fluid + power of gravity).
gravity_power = density * inner(gravity, u) * dxq

# Values at the strain points: e(u), the rheology (tau_y, eta, 0), x.
eu = e(u)
strain_rate_at_nodes = as_vector([eu[0, 0], eu[0, 1], eu[1, 1]])
rheology_at_nodes = as_vector([yield_stress, viscosity, 0.0 * yield_stress])

forms = [F, J, dissipation, gravity_power]
x = SpatialCoordinate(mesh)
position_at_nodes = as_vector([x[0], x[1]])
expressions = [(strain_rate_at_nodes, strain_points),
               (rheology_at_nodes, strain_points),
               (position_at_nodes, strain_points)]
