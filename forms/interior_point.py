# liquepipe — exact-yield Bingham Stokes flow as a second-order cone program
# solved by a primal–dual interior-point method (issue 22; Bleyer, CMAME 330,
# 2018; Andersen, Roos & Terlaky, Math. Program. 95, 2003). Paper Eqs. 1–3
# and 8 without inertia, 2D plane strain, Taylor–Hood P2/P1 on curved
# triangles. SI units.
#
# The flow minimises, over divergence-free u with the pipe's velocity on
# the pipe,
#     int eta gamma_dot^2/2 + tau_y gamma_dot dx - int rho g.u dx,
# gamma_dot = sqrt(2 D:D) (the paper's convention, Eq. 3), D = sym grad u.
# In the coordinates d = (D_xx, sqrt(2) D_xy, D_yy), |d| = sqrt(D:D) and the
# integrand is eta |d|^2 + s |d| with s = sqrt(2) tau_y. Integrated by the
# 3-point (degree 2) rule, as ALG2 (forms/augmented_lagrangian.py): at each
# point q a cone variable t_q >= |d_q| and its dual y_q, |y_q| <= s_q, the
# yield part of the deviatoric stress in the same coordinates (so that the
# stress is 2 eta D + Y, and |Y| = sqrt(Y:Y/2) <= tau_y: the yield
# criterion). The momentum residual is then
#     int (2 eta d(u) + y) . d(v) - p div v - q div u - rho g.v dx,
# and one interior-point iteration solves the Newton system of the
# perturbed optimality conditions with t_q and y_q eliminated point by
# point: y_q = y_q + W_q d(du) + r_q, W_q a 3x3 tangent. The global matrix
# has the sparsity of the regularised Newton Jacobian:
#     int (2 eta d(du) + W d(du)) . d(v) - dp div v - q div du dx.
# y, W and r are passed as DG1 fields that take their point values at the
# three points (a linear function is fixed by three points).
from ufl import (Coefficient, Constant, FiniteElement, FunctionSpace, JacobianDeterminant, action,
                 Measure, Mesh, MixedElement, SpatialCoordinate, TestFunction,
                 TrialFunction, VectorElement, as_matrix, as_vector, div, dot, grad,
                 inner, split, sqrt, sym, triangle)

coordinate_element = VectorElement("Lagrange", triangle, 2)
mesh = Mesh(coordinate_element)

P2 = VectorElement("Lagrange", triangle, 2)
P1 = FiniteElement("Lagrange", triangle, 1)
TH = MixedElement([P2, P1])
W = FunctionSpace(mesh, TH)
S = FunctionSpace(mesh, P1)
T3 = FunctionSpace(mesh, VectorElement("DG", triangle, 1, dim=3))
T9 = FunctionSpace(mesh, VectorElement("DG", triangle, 1, dim=9))

w = Coefficient(W)                 # (u [m/s], p [Pa])
u, p = split(w)
w_test = TestFunction(W)
v, q = split(w_test)
dw = TrialFunction(W)
du, dp = split(dw)
# The yield part of the stress y (d coordinates) [Pa]; during an iteration
# the right-hand side's y + r.
yield_part = Coefficient(T3)
tangent = Coefficient(T9)          # W_q, row-major [Pa s]
viscosity = Coefficient(S)         # eta(x) [Pa s], Eq. (5)
yield_stress = Coefficient(S)      # tau_y(x) [Pa], Eq. (4)

density = Constant(mesh)              # rho [kg/m^3]
gravity = Constant(mesh, shape=(2,))  # g [m/s^2]

ROOT2 = 2.0**0.5


def d(u):
    """The strain rate in the cone's coordinates (D_xx, sqrt 2 D_xy, D_yy)."""
    e = sym(grad(u))
    return as_vector([e[0, 0], ROOT2 * e[0, 1], e[1, 1]])


dxq = Measure("dx", domain=mesh, metadata={"quadrature_degree": 4})
# The cone points: basix's default degree-2 rule (Xiao-Gimbutas, 3 points,
# weights 1/6), as forms/augmented_lagrangian.py.
dxs = Measure("dx", domain=mesh, metadata={"quadrature_degree": 2})
strain_points = [[1.0 / 6.0, 1.0 / 6.0], [1.0 / 6.0, 2.0 / 3.0],
                 [2.0 / 3.0, 1.0 / 6.0]]

F = (inner(2.0 * viscosity * d(u) + yield_part, d(v)) * dxs
     + (- p * div(v) - q * div(u) - density * inner(gravity, v)) * dxq)
Wq = as_matrix([[tangent[0], tangent[1], tangent[2]],
                [tangent[3], tangent[4], tangent[5]],
                [tangent[6], tangent[7], tangent[8]]])
J = (inner(2.0 * viscosity * d(du) + dot(Wq, d(du)), d(v)) * dxs
     + (- dp * div(v) - q * div(du)) * dxq)

# J applied to a field `mode` of W (a rigid translation of the pipe): the
# column J g_i for the pipe velocity of a free pipe (the bordered solve).
mode = Coefficient(W)
J_mode = action(J, mode)

# The dissipation rate int 2 eta |d|^2 + y.d [W/m] (= int eta gamma_dot^2 +
# tau_y gamma_dot at the solution, where y.d = s |d|): the work rate F U of
# a dragged pipe.
dissipation = (2.0 * viscosity * inner(d(u), d(u)) + inner(yield_part, d(u))) * dxs

# Values at the cone points: d(u), (s = sqrt 2 tau_y, eta, quadrature
# weight w_q = |det J| / 6), x.
strain_at_points = d(u)
cone_data_at_points = as_vector([ROOT2 * yield_stress, viscosity,
                                 abs(JacobianDeterminant(mesh)) / 6.0])
x = SpatialCoordinate(mesh)
position_at_points = as_vector([x[0], x[1]])

forms = [F, J, J_mode, dissipation]
expressions = [(strain_at_points, strain_points),
               (cone_data_at_points, strain_points),
               (position_at_points, strain_points)]
