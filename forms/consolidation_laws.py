# liquepipe — the constitutive laws of the re-consolidation (paper Eqs. 12–14)
# as UFL, shared by the column model (forms/consolidation.py, 1D) and the
# plane model (forms/plane_consolidation.py, 2D). Imported by those files
# (ffcx runs with forms/ on PYTHONPATH); not a form file of its own.
#
# Total stresses are geostatic and constant in time, so with d the depth
# below the surface the vertical effective stress is
#     sigma'_v = gamma' d - u_e,
# and Eq. (12) integrates in closed form at fixed depth through the
# compliance integral Psi(sigma'_v) = int_0^s ds'/E_oed(max(s', floor)).
from ufl import Coefficient, Constant, conditional, eq, exp, le, ln, max_value


class ConsolidationLaws:
    """The coefficients, constants and laws of one cell type. `depth(x)` maps
    the spatial coordinate to the depth d below the surface [m]; `cell` may
    be a ufl.Mesh (curved cells) and `element` a ufl.FunctionSpace on it. Creates,
    in this order: u, u_previous, u_initial, psi_previous, psi_initial, dt,
    gamma_sat, gamma_w, e_initial, permeability_law, C_T,
    permeability_constant, chi, alpha, sigma_ref, sigma_floor,
    compliance_floor, compliance_coefficient, floor_power,
    inverse_one_minus_alpha, log_branch (the names the C++ binds)."""

    def __init__(self, cell, element, depth, zones=None):
        # Soil zones (the flow meshes' curved cells): `zones` = (DG0 space,
        # DG1 space, P1 space). Every soil parameter is then a cell field
        # (DG0, one value per zone), Psi is per cell at its vertices (DG1: a
        # node on a zone boundary has one value per side), and the geostatic
        # effective stress gamma' d becomes the buoyant overburden, a nodal
        # field integrated through the zones above each point.
        parameter = (lambda: Constant(cell)) if zones is None else (lambda: Coefficient(zones[0]))
        psi_space = element if zones is None else zones[1]
        self.u = Coefficient(element)           # u_e at t_{n+1} [Pa]
        self.u_previous = Coefficient(element)  # u_e at t_n [Pa]
        self.u_initial = Coefficient(element)   # u_e at t = 0 [Pa]
        # Compliance integral Psi at the nodes of the last accepted step and
        # of t = 0 (the storage term is integrated with the nodal rule, so
        # nodal values are exact there; this keeps the costly power laws out
        # of the Newton loop).
        self.psi_previous = Coefficient(psi_space)
        self.psi_initial = Coefficient(psi_space)

        self.dt = Constant(cell)                # time step [s]
        self.gamma_sat = parameter()            # saturated unit weight [N/m^3]
        self.gamma_w = Constant(cell)           # unit weight of pore water [N/m^3]
        self.e_initial = parameter()            # void ratio at t = 0 [-]

        # Permeability law: 0 = Eq. (13) (Adamidis & Madabhushi 2016), 1 = constant.
        self.permeability_law = parameter()
        self.C_T = parameter()                   # Eq. (13) [m/s]
        self.permeability_constant = parameter() # [m/s], law 1 only

        # Stiffness, Eq. (14) (Janbu 1963 / Muir Wood 2009). A constant
        # stiffness E is the case alpha = 0, chi = E/sigma_ref, set by the C++
        # parameter struct, which also precomputes the constant factors below
        # (once, not per quadrature point).
        self.chi = parameter()           # [-]
        self.alpha = parameter()         # [-]
        self.sigma_ref = parameter()     # [Pa]
        self.sigma_floor = parameter()   # [Pa] regularisation of the degenerate start
        self.compliance_floor = parameter()        # 1/E_oed(sigma_floor) [1/Pa]
        self.compliance_coefficient = parameter()  # sigma_ref^(alpha-1)/chi [Pa^(alpha-1)]
        self.floor_power = parameter()             # sigma_floor^(1-alpha)
        self.inverse_one_minus_alpha = parameter() # 1/(1-alpha), 0 when alpha = 1
        self.log_branch = parameter()              # 1 when alpha = 1: Psi has a log

        self.depth = depth
        self.gamma_buoyant = self.gamma_sat - self.gamma_w
        # gamma' d, or the buoyant overburden int (gamma_sat - gamma_w) dz of
        # the zones above the point [Pa]
        self.overburden = None if zones is None else Coefficient(element)

    def sigma_v_eff_of(self, ue):
        """Vertical effective stress [Pa]; total stress is constant in time."""
        if self.overburden is not None:
            return self.overburden - ue
        return self.gamma_buoyant * self.depth - ue

    def oedometer_stiffness_of(self, s):
        """Eq. (14) with the stress floored at sigma_floor [Pa]."""
        return self.chi * self.sigma_ref * (max_value(s, self.sigma_floor) / self.sigma_ref)**self.alpha

    def compliance_integral_of(self, s):
        """Psi(s) = int_0^s ds'/E_oed(max(s', floor)) [-]: natural strain."""
        s_m = max_value(s, self.sigma_floor)
        # s^(1 - alpha) as exp((1 - alpha) ln s): one logarithm serves both
        # branches (the generated code evaluates both sides of a
        # conditional; pow costs about a log and an exp).
        log_s = ln(s_m)
        power_part = conditional(eq(self.log_branch, 1.0), log_s - ln(self.sigma_floor),
                                 (exp((1.0 - self.alpha) * log_s) - self.floor_power)
                                 * self.inverse_one_minus_alpha)
        return conditional(le(s, self.sigma_floor), s * self.compliance_floor,
                           self.sigma_floor * self.compliance_floor
                           + self.compliance_coefficient * power_part)

    def void_ratio_of(self, ue):
        """Eq. (12) integrated in closed form at fixed depth [-]."""
        return (1.0 + self.e_initial) * exp(
            -(self.compliance_integral_of(self.sigma_v_eff_of(ue)) - self.psi_initial)) - 1.0

    def permeability_of(self, ue):
        """Eq. (13), with sigma'_v in kPa inside the exponential [m/s]."""
        s_kPa = max_value(self.sigma_v_eff_of(ue), 0.0) / 1000.0
        factor = 1.0 + 0.2 * exp(-100.0 * s_kPa)
        e = self.void_ratio_of(ue)
        k13 = self.C_T * (e * e * e) / (1.0 + e) * factor  # (not e**3: a libm pow call)
        return conditional(eq(self.permeability_law, 1.0), self.permeability_constant, k13)
