# liquepipe — Newtonian Stokes flow in 3D on tetrahedra: Taylor–Hood P2/P1
# on curved (P2-geometry) cells, the 3D twin of the Newtonian limit of
# bingham_stokes.py (issue 38, the Stokes sphere). SI units.
#
# sigma = -p I + 2 mu e(u), e = sym grad u; no body force (the verification
# flows are driven by boundary velocities only).
from ufl import (Coefficient, Constant, FacetNormal, FiniteElement,
                 FunctionSpace, Identity, Measure, Mesh, MixedElement,
                 TestFunctions, TrialFunctions, VectorElement, action, div,
                 grad, inner, split, sym, tetrahedron)

coordinate_element = VectorElement("Lagrange", tetrahedron, 2)
mesh = Mesh(coordinate_element)

P2 = VectorElement("Lagrange", tetrahedron, 2)
P1 = FiniteElement("Lagrange", tetrahedron, 1)
W = FunctionSpace(mesh, MixedElement([P2, P1]))

viscosity = Constant(mesh)               # mu [Pa s]
body_force = Constant(mesh, shape=(3,))  # f [N/m^3] (zero in the tests)


def strain_rate(u):
    return sym(grad(u))


# Bilinear Stokes operator (symmetric saddle point): momentum tested with v,
# incompressibility with q. P2 gradients on P2-geometry cells are not
# polynomial; degree 4 integrates the polynomial part exactly.
dxq = Measure("dx", domain=mesh, metadata={"quadrature_degree": 4})
u, p = TrialFunctions(W)
v, q = TestFunctions(W)
a = (2.0 * viscosity * inner(strain_rate(u), strain_rate(v))
     - p * div(v) - q * div(u)) * dxq
L = inner(body_force, v) * dxq

# The matrix the iterative solver's block preconditioner is built from
# (flow/SaddlePointSolver.h): the velocity block of `a` and, in the pressure
# block, -(1/mu) M_p, the inverse-viscosity-weighted pressure mass matrix
# that approximates the Schur complement -B A^-1 B^T (sign included).
a_precond = (2.0 * viscosity * inner(strain_rate(u), strain_rate(v))
             - (1.0 / viscosity) * p * q) * dxq

# Drag as a reaction: the residual of the momentum equation tested with
# `rigid_mode`, a W-function equal to the unit vector e at the velocity dofs
# of the sphere and zero elsewhere (and zero pressure). By Green's formula
#   a(w, rigid_mode) = int_{sphere} (sigma n_fluid) . e ds = -F . e,
# with F the force of the fluid on the sphere. It converges at twice the
# rate of the traction integral below (the traction needs gradients on the
# boundary; the reaction needs only the energy-norm error).
w = Coefficient(W)            # the solution (u [m/s], p [Pa])
rigid_mode = Coefficient(W)
reaction = action(action(a, w), rigid_mode)

# The same force as a traction integral over the sphere (facet tag 1 of
# meshing/SphereShell.h), along `direction` (a unit vector): a cross-check.
direction = Constant(mesh, shape=(3,))
uw, pw = split(w)
n = FacetNormal(mesh)
ds_sphere = Measure("ds", domain=mesh, subdomain_id=1,
                    metadata={"quadrature_degree": 6})
sigma = -pw * Identity(3) + 2.0 * viscosity * strain_rate(uw)
traction = -inner(sigma * n, direction) * ds_sphere

forms = [a, L, a_precond, reaction, traction]
