# liquepipe — ALE mesh motion: a smooth extension of the rigid pipe
# translation into the fluid mesh (paper: the PFEM remeshes instead; here the
# mesh follows the pipe and is regenerated only when it degrades).
#
# The mesh displacement is d(x) = (w - w_ref) phi(x) with phi the solution of
#     -div(k grad phi) = 0,  phi = 1 on the pipe, phi = 0 on the tank walls and
#     the free surface, natural (zero flux) on the symmetry line,
# so the pipe boundary translates rigidly (it stays an exact circle), the
# tank stays fixed and, on the half tank, nodes on the symmetry line slide
# along it. The stiffness k = (R/r)^stiffening, r the distance to the pipe
# centre, makes the elements near the pipe move almost rigidly and puts the
# distortion far away where elements are large (Masud & Hughes-type
# stiffening, written with the distance instead of the element size).
from ufl import (Coefficient, Constant, FiniteElement, FunctionSpace, Mesh,
                 SpatialCoordinate, TestFunction, TrialFunction, VectorElement,
                 derivative, dx, grad, inner, sqrt, triangle)

coordinate_element = VectorElement("Lagrange", triangle, 2)
mesh = Mesh(coordinate_element)
V = FunctionSpace(mesh, FiniteElement("Lagrange", triangle, 2))
extension = Coefficient(V)  # phi, written as a residual: one Newton step solves it
psi = TestFunction(V)

pipe_centre = Constant(mesh, shape=(2,))  # [m], reference position
pipe_radius = Constant(mesh)              # R [m]
stiffening = Constant(mesh)               # exponent of (R/r) [-]

x = SpatialCoordinate(mesh)
r = sqrt(inner(x - pipe_centre, x - pipe_centre))
k = (pipe_radius / r) ** stiffening
F = k * inner(grad(extension), grad(psi)) * dx(metadata={"quadrature_degree": 4})
J = derivative(F, extension, TrialFunction(V))

forms = [F, J]
