"""Lagrangian dynamics of the PAM arm in the PAM length changes (Seed Eqs. 6.22-6.31).

Generalized coordinates q[3 i + j] = L_ij - h_i0 (PAM j of section i, positive =
lengthening). Kinetic energy of the bending-section centres of gravity and the dividers
(Seed Eq. 6.22, optionally the dividers' rotation and a Gauss-Legendre integral of each
bending section over s instead of its lumped centre), potential of gravity
V = -sum m g . p (DESIGN slip 6) plus the ossicle potential, and

    M(q) q'' + C(q, q') q' + G(q) = -F(L, P) - D q'

with C from the Christoffel symbols (Seed Eq. 6.27; DESIGN slip 7: C is not damping),
G = dV/dq (Seed Eq. 6.31), F the PAM tension (pamarm.pam.actuator: the seed's law, slack
past free contraction, defined at every length) and D optional viscous damping. V also
holds the structure: the ossicles' bending limit and stack contact (pamarm.arm.ossicles)
and the buckling tubes of unbraced PAMs (pamarm.arm.buckling). Everything is built once as
CasADi SX and exposed as ca.Function.
"""

from functools import cached_property

import casadi as ca
import numpy as np

from ..errors import InputError, require_bool, require_finite, require_integer, require_nonnegative
from ..numeric import is_symbolic
from ..pam.actuator import actuator_force, extended_force
from ..pam.models import check_model
from ..pam.parameters import PamParameters
from ..pam.presets import load_preset
from .buckling import column_potential
from .description import PAMS_PER_SECTION, ArmDescription
from .kinematics import arc_position, chain, payload_position
from .ossicles import ossicle_potential, stack_potential
from ..units import P_ATM

DEFAULT_DAMPING = 50.0
"""Viscous damping per PAM (N s/m) of the exported arm, the optimizer's plant and the
scenarios: an assumption, the seed gives none (DESIGN slip 7: C is not damping). With it
the ~100 Hz axial modes are overdamped, so an optimized reach played back arrives
(docs/optimize.md); ArmModel itself defaults to the undamped Lagrangian."""

SEED_PHYSICS = {"slack": True, "contact": True, "buckling": True}
"""ArmModel options of the seed's arm: slack PAMs, the ossicle stack's contact, buckling
tubes in sections without ossicles (docs/arm_statics.md); the defaults of ArmBuild, hence
of the arm FMU, the optimizer's and the MPC's plant, and the experiments' model."""

KINETIC_MODELS = ("lumped", "quadrature")
"""How a bending section's kinetic energy is taken: at its centre of gravity (seed) or
integrated over s with Gauss-Legendre quadrature."""

QUADRATURE_NODES = 6
"""Gauss-Legendre nodes on s in [0, 1] for kinetic="quadrature"."""


def _vee(skew):
    """Vector of a 3x3 skew-symmetric matrix, (S32, S13, S21)."""
    return ca.vertcat(skew[2, 1], skew[0, 2], skew[1, 0])


def _margin(values):
    """Smallest entry, or -1 if any entry is NaN (NaN fails both v >= 0 and v < 0)."""
    return ca.mmin(ca.if_else(values >= 0, values, ca.if_else(values < 0, values, -1.0)))


class ArmModel:
    """CasADi model of an arm description: energies, M, C, G, PAM forces and the ODE.

    kinetic: "lumped" (bending-section mass at its centre of gravity, seed Eq. 6.22) or
    "quadrature" (1/2 m int_0^1 |dp/dt(s)|^2 ds). divider_rotation adds the dividers'
    rotational kinetic energy (solid cylinders of divider_radius and divider_length).
    damping: viscous coefficient per PAM (N s/m), a number or n_q numbers.
    pams: one PamParameters per section in place of the sections' presets (None: the
    presets). parameters: the SX symbols that description, pams and damping may hold in
    place of numbers (the arm FMU's tunable parameters, pamarm.components.arm_parameters);
    every Function then takes them as its last input, "parameters".
    slack: the braids cannot push (pamarm.pam.actuator.actuator_force; False: the seed's
    law extrapolated past free contraction, pamarm.pam.actuator.extended_force).
    contact: the ossicle stack's axial contact in sections with ossicles (pamarm.arm.ossicles).
    buckling: the PAMs of sections without ossicles are slack and carry compression as
    buckling latex tubes (pamarm.arm.buckling; the seed's reason for the ossicles, Sec. 5.2).
    With slack, contact and buckling off (ArmModel's defaults) the model is the seed's
    constant-curvature model with PAMs that push as the law extrapolates; SEED_PHYSICS turns
    all three on: the experiments of Ch. 5-6, the arm CLI and report, and ArmBuild's
    defaults (the arm FMU, the OCP's and the MPC's plant; docs/arm_statics.md).

    Functions (SX, attributes): mass_matrix(q), coriolis(q, qd), kinetic_energy(q, qd)
    (payload inertia at description.payload_mass), mass_matrix_payload(q, payload),
    bias(q, qd, payload) = C qd, gravity(q, payload), potential(q,
    payload), pam_forces(q, P_gauge), ode(x, u) with x = [q; qd], u = [P_gauge; payload]
    (payload inertia and weight from u), tip_position(q), tip_rotation(q),
    section_angles(q) -> [theta_1..N, phi_1..N].
    """

    def __init__(self, description: ArmDescription, *, kinetic: str = "lumped",
                 divider_rotation: bool = False, damping=0.0,
                 quadrature_nodes: int = QUADRATURE_NODES, buckling: bool = False,
                 pams=None, parameters=None, slack: bool = False, contact: bool = False):
        if not isinstance(description, ArmDescription):
            raise InputError("description", type(description).__name__, "an ArmDescription")
        if kinetic not in KINETIC_MODELS:
            raise InputError("kinetic", kinetic, f"one of {KINETIC_MODELS}")
        require_bool("divider_rotation", divider_rotation)
        require_integer("quadrature_nodes", quadrature_nodes, 1)
        self.description = description
        self.kinetic = kinetic
        self.divider_rotation = divider_rotation
        self.buckling = require_bool("buckling", buckling)
        self.slack = require_bool("slack", slack)
        self.contact = require_bool("contact", contact)
        self.quadrature_nodes = quadrature_nodes
        self.n_q = description.n_q
        self.damping = self._damping_vector(damping)
        try:
            check_model(description.pam_model)
        except InputError:
            raise InputError("pam_model", description.pam_model,
                             "one of gaylord, force_balance, mooney_rivlin") from None
        self.pams = [self._preset(i, s.pam_preset) for i, s in enumerate(description.sections)] \
            if pams is None else self._pam_list(pams)
        self.parameters = ca.SX(0, 1) if parameters is None else ca.vec(ca.SX(parameters))
        if not self.parameters.is_valid_input():
            raise InputError("parameters", str(parameters), "CasADi SX symbols")
        self._q = ca.SX.sym("q", self.n_q)
        self._qd = ca.SX.sym("qd", self.n_q)
        self._payload = ca.SX.sym("payload_mass")
        self._poses = chain(description, self._q)

    def _damping_vector(self, damping) -> np.ndarray:
        """Per-PAM damping coefficients from a number or a sequence of n_q numbers."""
        values = np.atleast_1d(np.asarray(damping, dtype=object))
        if values.size == 1:
            values = np.repeat(values, self.n_q)
        if values.size != self.n_q:
            raise InputError("damping", damping, f"a number or {self.n_q} numbers (N s/m)")
        values = [v if is_symbolic(v) else require_nonnegative(f"damping[{k}]", v)
                  for k, v in enumerate(values)]
        return np.array(values, dtype=object if is_symbolic(*values) else float)

    def _pam_list(self, pams) -> list:
        """One PamParameters per section, given in place of the sections' presets."""
        pams = list(pams)
        if len(pams) != self.description.n_sections or not all(
                isinstance(p, PamParameters) for p in pams):
            raise InputError("pams", pams, f"{self.description.n_sections} PamParameters, "
                             "one per section")
        return pams

    def _function(self, name, inputs, outputs, input_names, output_names, options=None):
        """ca.Function of the model's inputs; with symbolic description entries (the
        parameters given to the constructor) these come last, as input "parameters"."""
        if self.parameters.numel():
            inputs, input_names = [*inputs, self.parameters], [*input_names, "parameters"]
        return ca.Function(name, inputs, outputs, input_names, output_names, options or {})

    @staticmethod
    def _preset(index: int, name: str):
        """The PAM parameters of a section, the error naming the section's field."""
        try:
            return load_preset(name)
        except InputError as error:
            raise InputError(f"sections[{index}].pam_preset", name, error.expected) from None

    @property
    def _damping_column(self):
        """The per-PAM damping as a column (numbers or symbols)."""
        return ca.vertcat(*self.damping)

    # --- energies (SX expressions) -----------------------------------------------------

    def _velocity(self, position):
        """Time derivative of a position expression along qd (forward-mode AD)."""
        return ca.jtimes(position, self._q, self._qd)

    @cached_property
    def _mass_points(self) -> list:
        """(mass, position) of every point mass of the kinetic energy.

        Bending sections at their centre of gravity (lumped, Seed Eq. 6.22) or at
        Gauss-Legendre nodes in s with weighted masses (quadrature); dividers at their
        centres; the payload (mass symbol) where it hangs.
        """
        points = []
        nodes, weights = np.polynomial.legendre.leggauss(self.quadrature_nodes)
        for section, pose in zip(self.description.sections, self._poses):
            if self.kinetic == "lumped":
                points.append((section.mass, pose.centroid))
            else:
                for node, weight in zip(nodes, weights):
                    local = arc_position(pose.h, *pose.bending, 0.5 * (node + 1.0))
                    points.append((0.5 * weight * section.mass,
                                   pose.base + ca.mtimes(pose.base_rotation, local)))
            points.append((section.divider_mass, pose.divider_centre))
        points.append((self._payload, payload_position(self.description, self._poses)))
        return points

    @cached_property
    def _rigid_bodies(self) -> list:
        """(inertia diagonal, body angular velocity) of the dividers, if rotation is on."""
        if not self.divider_rotation:
            return []
        bodies = []
        for section, pose in zip(self.description.sections, self._poses):
            rotation = pose.rotation
            rotation_rate = ca.reshape(self._velocity(ca.vec(rotation)), 3, 3)
            omega = _vee(ca.mtimes(rotation.T, rotation_rate))
            m, rho, d = section.divider_mass, section.divider_radius, section.divider_length
            transverse = m * (3.0 * rho * rho + d * d) / 12.0
            bodies.append((ca.vertcat(transverse, transverse, 0.5 * m * rho * rho), omega))
        return bodies

    @cached_property
    def _kinetic_expr(self):
        """T(q, qd, payload) = 1/2 sum m |v|^2 (+ 1/2 w.I w): Seed Eq. 6.22 with options."""
        energy = 0.0
        for mass, position in self._mass_points:
            v = self._velocity(position)
            energy = energy + 0.5 * mass * ca.dot(v, v)
        for inertia, omega in self._rigid_bodies:
            energy = energy + 0.5 * ca.dot(omega, inertia * omega)
        return energy

    @cached_property
    def _point_jacobian(self):
        """Stacked positions of all point masses, their Jacobian and d2p/dt2 at q'' = 0."""
        positions = ca.vertcat(*[position for _, position in self._mass_points])
        velocity = self._velocity(positions)
        return ca.jacobian(positions, self._q), self._velocity(velocity)

    @cached_property
    def _mass_expr(self):
        """M(q, payload) = sum m J^T J + sum Jw^T I Jw (Seed Eqs. 6.25-6.26)."""
        jac, _ = self._point_jacobian
        masses = ca.vertcat(*[ca.repmat(mass, 3, 1) for mass, _ in self._mass_points])
        mass_matrix = ca.mtimes(jac.T, masses * jac)
        for inertia, omega in self._rigid_bodies:
            jac_w = ca.jacobian(omega, self._qd)
            mass_matrix = mass_matrix + ca.mtimes(jac_w.T, inertia * jac_w)
        # mirror the lower triangle: the upper products then drop out of the SX graph
        return ca.tril(mass_matrix) + ca.tril(mass_matrix, False).T

    def _bias_expr(self):
        """C(q, qd) qd without forming C: sum m J^T (d2p/dq2)[qd, qd] for the point masses,
        Jw^T (I dJw/dt qd + w x I w) for the dividers (Lagrange = Christoffel form, Eq. 6.27).
        """
        jac, acceleration = self._point_jacobian
        masses = ca.vertcat(*[ca.repmat(mass, 3, 1) for mass, _ in self._mass_points])
        bias = ca.mtimes(jac.T, masses * acceleration)
        for inertia, omega in self._rigid_bodies:
            jac_w = ca.jacobian(omega, self._qd)
            torque = inertia * self._velocity(omega) + ca.cross(omega, inertia * omega)
            bias = bias + ca.mtimes(jac_w.T, torque)
        return bias

    @cached_property
    def _potential_expr(self):
        """V(q, payload) = -g . (sum m p) + ossicle potentials (DESIGN slip 6)."""
        g = ca.DM(self.description.gravity)
        weighted = ca.DM.zeros(3, 1)
        for section, pose in zip(self.description.sections, self._poses):
            weighted = weighted + section.mass * pose.centroid \
                + section.divider_mass * pose.divider_centre
        weighted = weighted + self._payload * payload_position(self.description, self._poses)
        return -ca.dot(g, weighted) + self._structure_potential()

    def _structure_potential(self):
        """Energy of each section's structure: the ossicles' bending limit and, with contact,
        their stack; with buckling, the tubes of the PAMs no ossicles brace."""
        energy = 0.0
        for i, (section, pose) in enumerate(zip(self.description.sections, self._poses)):
            if section.ossicles:
                bx, by = pose.bending
                energy = energy + ossicle_potential(
                    bx * bx + by * by, section.ossicle_limit_angle,
                    section.ossicle_stiffness, section.ossicle_transition)
                if self.contact:
                    energy = energy + stack_potential(
                        pose.h, section.rest_length - section.ossicle_stack_gap,
                        section.ossicle_stack_stiffness, section.ossicle_stack_transition)
            elif self.buckling:
                for j in range(PAMS_PER_SECTION):
                    energy = energy + column_potential(self.pams[i],
                                                       self._q[PAMS_PER_SECTION * i + j],
                                                       section.pam_confinement)
        return energy

    def _pam_force_expr(self, pressure):
        """Tension of every PAM at L_ij = h_i0 + q_ij and gauge pressure P_ij (N): the
        actuator force (slack braid) or, with slack=False, the law extrapolated."""
        forces = []
        for i, section in enumerate(self.description.sections):
            unbraced = self.buckling and not section.ossicles
            law = actuator_force if self.slack or unbraced else extended_force
            for j in range(PAMS_PER_SECTION):
                k = PAMS_PER_SECTION * i + j
                forces.append(law(self.pams[i], section.rest_length + self._q[k],
                                  pressure[k], self.description.pam_model))
        return ca.vertcat(*forces)

    def _at_description_payload(self, expression):
        """Substitute the description's payload mass for the payload symbol."""
        return ca.substitute(expression, self._payload, self.description.payload_mass)

    # --- public CasADi Functions -------------------------------------------------------

    @cached_property
    def kinetic_energy(self) -> ca.Function:
        """T(q, qd) in J, payload inertia at description.payload_mass (Seed Eq. 6.22)."""
        return self._function("kinetic_energy", [self._q, self._qd],
                           [self._at_description_payload(self._kinetic_expr)],
                           ["q", "qd"], ["T"])

    @cached_property
    def mass_matrix(self) -> ca.Function:
        """M(q), symmetric positive definite (Seed Eqs. 6.25-6.26)."""
        return self._function("mass_matrix", [self._q],
                           [self._at_description_payload(self._mass_expr)], ["q"], ["M"])

    @cached_property
    def mass_matrix_payload(self) -> ca.Function:
        """M(q, payload) with the payload mass as an argument (Seed Eqs. 6.25-6.26)."""
        return self._function("mass_matrix_payload", [self._q, self._payload], [self._mass_expr],
                           ["q", "payload_mass"], ["M"])

    @cached_property
    def bias(self) -> ca.Function:
        """C(q, qd) qd with the payload mass as an argument, without forming C (Seed Eq. 6.27)."""
        return self._function("bias", [self._q, self._qd, self._payload], [self._bias_expr()],
                           ["q", "qd", "payload_mass"], ["Cqd"])

    @cached_property
    def coriolis(self) -> ca.Function:
        """C(q, qd) from the Christoffel symbols of M (Seed Eq. 6.27); dM/dt - 2C is skew."""
        mass = self._at_description_payload(self._mass_expr)
        mass_rate = ca.reshape(ca.jtimes(ca.vec(mass), self._q, self._qd), self.n_q, self.n_q)
        a = ca.jacobian(ca.mtimes(mass, self._qd), self._q)
        return self._function("coriolis", [self._q, self._qd],
                           [0.5 * (mass_rate + a - a.T)], ["q", "qd"], ["C"])

    def _inertial_forces_expr(self, a):
        """M(q, payload) a + C(q, qd) qd as sum m J^T p'' (+ Jw^T (I w' + w x I w)), without
        forming M or C (the left side of Seed Eq. 6.24)."""
        positions = ca.vertcat(*[position for _, position in self._mass_points])
        masses = ca.vertcat(*[ca.repmat(mass, 3, 1) for mass, _ in self._mass_points])
        accelerations = ca.jtimes(self._velocity(positions), self._q, self._qd) \
            + ca.jtimes(positions, self._q, a)
        forces = ca.jtimes(positions, self._q, masses * accelerations, True)
        for inertia, omega in self._rigid_bodies:
            omega_rate = ca.jtimes(omega, self._q, self._qd) + ca.jtimes(omega, self._qd, a)
            torque = inertia * omega_rate + ca.cross(omega, inertia * omega)
            forces = forces + ca.mtimes(ca.jacobian(omega, self._qd).T, torque)
        return forces

    @cached_property
    def inertial_forces(self) -> ca.Function:
        """M(q) a + C(q, qd) qd without forming M or C: the left side of Seed Eq. 6.24 for an
        implicit (acceleration as unknown) formulation, about three times fewer operations
        than d/dt(dT/dqd) - dT/dq."""
        a = ca.SX.sym("a", self.n_q)
        return self._function("inertial_forces", [self._q, self._qd, a],
                           [self._at_description_payload(self._inertial_forces_expr(a))],
                           ["q", "qd", "a"], ["Mqdd_Cqd"])

    @cached_property
    def residual(self) -> ca.Function:
        """r(x, u, a) = M a + C qd + G + F(L, P) + D qd, zero where a = q'' of ode (Seed Eq.
        6.24 in implicit form), x = [q; qd], u = [P_gauge; payload_mass]; dr/da = M(q). About
        0.7 times the operations of ode (no M, no solve): implicit integrators use it."""
        pressure = ca.SX.sym("P_gauge", self.n_q)
        a = ca.SX.sym("a", self.n_q)
        value = self._inertial_forces_expr(a) + ca.gradient(self._potential_expr, self._q) \
            + self._pam_force_expr(pressure) + self._damping_column * self._qd
        return self._function("arm_residual", [ca.vertcat(self._q, self._qd),
                                            ca.vertcat(pressure, self._payload), a],
                           [value], ["x", "u", "a"], ["r"], {"cse": True})

    @cached_property
    def potential(self) -> ca.Function:
        """V(q, payload) in J: gravity of all masses and payload, plus ossicles."""
        return self._function("potential", [self._q, self._payload], [self._potential_expr],
                           ["q", "payload_mass"], ["V"])

    @cached_property
    def gravity(self) -> ca.Function:
        """G(q, payload) = dV/dq in N (Seed Eq. 6.31 with the ossicle potential included)."""
        return self._function("gravity", [self._q, self._payload],
                           [ca.gradient(self._potential_expr, self._q)],
                           ["q", "payload_mass"], ["G"])

    @cached_property
    def pam_forces(self) -> ca.Function:
        """F(q, P_gauge): PAM tensions in N (positive pulls); the generalized force is -F."""
        pressure = ca.SX.sym("P_gauge", self.n_q)
        return self._function("pam_forces", [self._q, pressure], [self._pam_force_expr(pressure)],
                           ["q", "P_gauge"], ["F"])

    @cached_property
    def ode(self) -> ca.Function:
        """xdot = f(x, u), x = [q; qd], u = [P_gauge (n_q); payload_mass (1)] (Seed Eq. 6.24).

        q'' = M^-1 (-F(L, P) - D qd - C qd - G) by a Cholesky solve, payload inertia and
        weight from u.
        """
        pressure = ca.SX.sym("P_gauge", self.n_q)
        u = ca.vertcat(pressure, self._payload)
        x = ca.vertcat(self._q, self._qd)
        rhs = -self._pam_force_expr(pressure) - self._damping_column * self._qd \
            - self._bias_expr() - ca.gradient(self._potential_expr, self._q)
        upper = ca.chol(self._mass_expr)  # M = U^T U, M is positive definite
        acceleration = ca.solve(upper, ca.solve(upper.T, rhs))
        return self._function("arm_ode", [x, u], [ca.vertcat(self._qd, acceleration)],
                           ["x", "u"], ["xdot"], {"cse": True})

    @cached_property
    def tip_position(self) -> ca.Function:
        """End of the last divider in the base frame (m)."""
        return self._function("tip_position", [self._q], [self._poses[-1].end], ["q"], ["p"])

    @cached_property
    def tip_rotation(self) -> ca.Function:
        """Orientation of the last divider in the base frame."""
        return self._function("tip_rotation", [self._q], [self._poses[-1].rotation], ["q"], ["R"])

    @cached_property
    def section_angles(self) -> ca.Function:
        """[theta_1..N, phi_1..N] (rad); theta = |b| is not smooth at 0: for reports only."""
        thetas, phis = [], []
        for pose in self._poses:
            bx, by = pose.bending
            thetas.append(ca.sqrt(bx * bx + by * by))
            phis.append(ca.atan2(by, bx))
        return self._function("section_angles", [self._q], [ca.vertcat(*thetas, *phis)],
                           ["q"], ["angles"])

    @cached_property
    def section_lengths(self) -> ca.Function:
        """[h_1..N] section lengths (m), Seed Eq. 6.3."""
        return self._function("section_lengths", [self._q], [ca.vertcat(*[p.h for p in self._poses])],
                           ["q"], ["h"])


    @cached_property
    def input_checks(self) -> list:
        """(message, ca.Function (x, u) -> scalar that must be >= 0) for FMU input guards."""
        x = ca.vertcat(self._q, self._qd)
        pressure = ca.SX.sym("P_gauge", self.n_q)
        u = ca.vertcat(pressure, self._payload)
        lengths = ca.vertcat(*[s.rest_length + self._q[PAMS_PER_SECTION * i + j]
                               for i, s in enumerate(self.description.sections)
                               for j in range(PAMS_PER_SECTION)])
        checks = [("every PAM length must stay > 0", _margin(lengths)),
                  ("absolute PAM pressure must be >= 0", _margin(pressure + P_ATM)),
                  ("payload mass must be >= 0", _margin(self._payload)),
                  ("the state must be finite", _margin(1e300 - ca.fabs(x)))]
        return [(message, self._function(f"check_{k}", [x, u], [value], ["x", "u"], ["margin"]))
                for k, (message, value) in enumerate(checks)]

    def check_input(self, x, u):
        """Numeric x (2 n_q) and u (n_q + 1) as arrays, or InputError naming the entry."""
        x = self._finite_vector("x", x, 2 * self.n_q)
        u = self._finite_vector("u", u, self.n_q + 1)
        for k in range(self.n_q):
            if self.description.sections[k // PAMS_PER_SECTION].rest_length + x[k] <= 0.0:
                raise InputError(f"x[{k}]", x[k], "a length change that keeps the PAM > 0")
            if u[k] < -P_ATM:
                raise InputError(f"u[{k}]", u[k], f"a gauge pressure >= {-P_ATM} Pa")
        require_nonnegative(f"u[{self.n_q}] (payload_mass)", u[self.n_q])
        return x, u

    @staticmethod
    def _finite_vector(name: str, values, size: int) -> np.ndarray:
        """values as a float vector of the given size, every entry finite."""
        flat = np.ravel(np.asarray(values, dtype=object))
        if flat.size != size:
            raise InputError(name, list(flat), f"{size} numbers")
        return np.array([require_finite(f"{name}[{k}]", v) for k, v in enumerate(flat)])


def kinetic_lumping_ratio(description: ArmDescription, q, qd) -> dict:
    """How far the lumped CoG kinetic energy is from the integral over s (Godage's 1/0.57).

    Returns the ratios quadrature/lumped of the bending sections' kinetic energy alone
    ("sections") and of the whole arm ("arm") at the state (q, qd).
    """
    sections_only = description.replace(sections=tuple(
        s.replace(divider_mass=0.0) for s in description.sections), payload_mass=0.0)
    ratios = {}
    for key, arm in (("sections", sections_only), ("arm", description)):
        lumped = float(ArmModel(arm, kinetic="lumped").kinetic_energy(q, qd))
        integral = float(ArmModel(arm, kinetic="quadrature").kinetic_energy(q, qd))
        if lumped <= 0.0:
            raise InputError("qd", list(np.ravel(qd)), "a velocity that moves the arm")
        ratios[key] = integral / lumped
    return ratios
