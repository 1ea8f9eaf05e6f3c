# liquepipe — 2D (plane strain) post-liquefaction re-consolidation: the
# paper's Eqs. (11)-(14) on the soil's cross-section, u_e(x, y, t) [Pa].
# y is up (the flow mesh's frame); the depth below the surface y_s is
# d = y_s - y. SI units throughout.
#
# Rendulic-type uncoupled consolidation with geostatic total stresses:
#     du_e/dt = (E_oed/gamma_w) div(k grad u_e)          (Eq. 11 in 2D)
#     de/dt   = (1 + e)/E_oed du_e/dt                    (Eq. 12)
# which, as in 1D (forms/consolidation.py), combine into the conservative
# mixed form d/dt ln(1 + e) = div((k/gamma_w) grad u_e) with ln(1+e) an
# algebraic function of sigma'_v = gamma' d - u_e. For a laterally uniform
# layer grad u_e is vertical and this is exactly Eqs. (11)-(12).
#
# Backward Euler with the storage term on the nodal rule (lumped): monotone,
# and the water leaving through the drained boundaries equals the volume
# change to the Newton tolerance (the consistent boundary fluxes are the
# residuals at the drained nodes).
import numpy
from ufl import (Constant, FiniteElement, FunctionSpace, Mesh, SpatialCoordinate,
                 TestFunction, TrialFunction, VectorElement, derivative, dx, grad, inner,
                 quadrilateral, triangle)

from consolidation_laws import ConsolidationLaws

# Triangles (the flow meshes) and quadrilaterals. On a column of rectangles
# (Q1, 2x2 Gauss for the diffusion, the vertex rule for the storage) a
# laterally uniform state gives exactly the column model's equations (P1,
# 2-point Gauss, nodal storage): the test that the plane model is the column
# model where it should be (tests/test_plane_consolidation.cpp).
VERTICES = {triangle: [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
            quadrilateral: [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]}


def plane_consolidation(cell, geometry_degree=1):
    element = FiniteElement("Lagrange", cell, 1)
    if geometry_degree == 1:
        domain, space = cell, element
    else:
        # The flow meshes: curved 6-node triangles (forms/bingham_stokes.py),
        # u_e P1 at their vertices (the consolidation on the flow mesh).
        domain = Mesh(VectorElement("Lagrange", cell, geometry_degree))
        space = FunctionSpace(domain, element)
        zones = (FunctionSpace(domain, FiniteElement("DG", cell, 0)),
                 FunctionSpace(domain, FiniteElement("DG", cell, 1)), space)
    v = TestFunction(space)
    du = TrialFunction(space)
    surface_elevation = Constant(domain)  # y of the drained surface [m]
    x = SpatialCoordinate(domain)
    laws = ConsolidationLaws(domain, space, surface_elevation - x[1],
                             None if geometry_degree == 1 else zones)
    vertices = VERTICES[cell]
    # Nodal (vertex) rule for the storage terms, as in 1D.
    dx_nodal = dx(domain=domain, metadata={"quadrature_rule": "custom",
                            "quadrature_points": numpy.array(vertices),
                            "quadrature_weights": numpy.full(len(vertices), 1.0 / len(vertices))
                            * (0.5 if cell == triangle else 1.0)})
    # Diffusion: 3 points on a triangle (degree 2), 2x2 Gauss on a
    # quadrilateral (as the column model's 2-point Gauss).
    dxq = dx(domain=domain, metadata={"quadrature_degree": 2 if cell == triangle else 3})

    sigma_v_eff = laws.sigma_v_eff_of(laws.u)
    permeability = laws.permeability_of(laws.u)
    compliance_integral = laws.compliance_integral_of(sigma_v_eff)
    F = ((laws.psi_previous - compliance_integral) / laws.dt * v * dx_nodal
         + permeability / laws.gamma_w * inner(grad(laws.u), grad(v)) * dxq)
    names = {
        "F": F,
        "J": derivative(F, laws.u, du),
        # The water expelled since t = 0 per metre of pipe [m^2] (the integral
        # of the natural volumetric strain), and the integral of u_e [Pa m^2].
        "expelled_water": (compliance_integral - laws.psi_initial) * dx_nodal,
        "excess_pore_pressure_integral": laws.u * dx_nodal,
        # int (u_e(0) - u_e) dA: the degree of dissipation without the
        # cancellation of 1 - int u_e / int u_e(0) early on.
        "dissipated_pore_pressure_integral": (laws.u_initial - laws.u) * dx_nodal,
        # Nodal fields (P1 interpolation points: the vertices).
        "compliance_integral": compliance_integral,
        "sigma_v_eff": sigma_v_eff,
        "void_ratio": laws.void_ratio_of(laws.u),
        "permeability": permeability,
        "oedometer_stiffness": laws.oedometer_stiffness_of(sigma_v_eff),
    }
    coefficients = {"u": laws.u, "u_previous": laws.u_previous, "u_initial": laws.u_initial,
                    "psi_previous": laws.psi_previous, "psi_initial": laws.psi_initial}
    soil = ("gamma_sat", "e_initial", "permeability_law", "C_T", "permeability_constant",
            "chi", "alpha", "sigma_ref", "sigma_floor", "compliance_floor",
            "compliance_coefficient", "floor_power", "inverse_one_minus_alpha", "log_branch")
    constants = {n: getattr(laws, n) for n in (
        "dt", "gamma_sat", "gamma_w", "e_initial", "permeability_law", "C_T",
        "permeability_constant", "chi", "alpha", "sigma_ref", "sigma_floor",
        "compliance_floor", "compliance_coefficient", "floor_power",
        "inverse_one_minus_alpha", "log_branch")}
    if laws.overburden is not None:
        # Zones: the soil parameters are cell fields (coefficients), and the
        # overburden is a nodal one.
        for n in soil:
            coefficients[n] = constants.pop(n)
        coefficients["overburden"] = laws.overburden
    constants["surface_elevation"] = surface_elevation
    return names, coefficients, constants, vertices


# ffcx names forms, expressions, coefficients and constants by the module's
# variable names: the straight triangle's are plain (F, J, u, dt, ...), the
# quadrilateral's end in _quadrilateral, the curved (P2-geometry) triangle's
# in _curved (the C++ binds them so).
forms = []
expressions = []
for _cell, _degree, _suffix in ((triangle, 1, ""), (quadrilateral, 1, "_quadrilateral"),
                                (triangle, 2, "_curved")):
    _names, _coefficients, _constants, _vertices = plane_consolidation(_cell, _degree)
    for _n in ("F", "J", "expelled_water", "excess_pore_pressure_integral",
               "dissipated_pore_pressure_integral"):
        globals()[_n + _suffix] = _names[_n]
        forms.append(_names[_n])
    for _n in ("compliance_integral", "sigma_v_eff", "void_ratio", "permeability",
               "oedometer_stiffness"):
        globals()[_n + _suffix] = _names[_n]
        expressions.append((_names[_n], _vertices))
    for _n, _o in list(_coefficients.items()) + list(_constants.items()):
        globals()[_n + _suffix] = _o
