"""Arm components: one bending section with its divider, and the N-section arm.

Both wrap pamarm.arm.dynamics.ArmModel: states q (PAM length changes, positive =
lengthening) and their rates; inputs the absolute PAM pressures and the tip payload;
parameters the ambient pressure and the arm's physical parameters, settable before
initialization (pamarm.components.arm_parameters: geometry, masses, ossicles, damping,
the PAM laws' coefficients; the generated C reads them from its parameter vector);
outputs PAM lengths, internal volumes and volume rates (for the pneumatic chambers), PAM
tensions, section angles and planes, tip position and orientation (Seed Eqs. 6.1-6.31).
"""

from __future__ import annotations

import casadi as ca

from ..arm.build import ArmBuild
from ..arm.description import PAMS_PER_SECTION
from ..arm.statics import dead_bands
from ..errors import InputError
from ..pam.actuator import actuator_volume
from ..units import P_ATM
from .arm_parameters import range_checks, symbolic_arm, tunable_parameters
from .base import Component, Variable, register
from .pneumatics import MAX_PORT_PRESSURE


DEFAULT_PRESSURES = (150e3, 50e3, 50e3)
"""Start pressures of the three PAMs of every section above their dead band (Pa, added to
P_DB): the default experiment bends."""

MAX_PRESSURE = MAX_PORT_PRESSURE
"""Highest absolute PAM pressure (Pa) the arm takes: the pneumatic system's 10 bar gauge
(pamarm.components.pneumatics.MAX_PORT_PRESSURE). The seed tests its PAMs to 621 kPa gauge
(pamarm.arm.statics.P_MAX_GAUGE), but a chamber fed at 600 kPa is compressed above that
when its PAM is stretched (the three-section example reaches 632 kPa), so the FMU must take
it; above 621 kPa the force laws are extrapolated."""

MAX_SECTIONS = 6
"""Most sections an arm component may have: the FMU's generated C code grows about as the
cube of the sections (CasADi's Jacobians of the dynamics). Measured (two cores shared, load
about 6): 3 sections generate 4.6 MB of C in 5 s (a cold build takes about 36 s on an idle
machine); 6 sections 22 MB in 44 s, whose Jacobian file (19 MB, -O1) alone took 12 min to
compile; 10 sections would be about 5x that again. docs/fmu.md has the figures."""

SOLVER_TOLERANCE = 1e-5
"""Default solver_tolerance of the arm FMUs. Measured on the default scenario (2 s) against
CVODES at 1e-11: states within 7.4e-5 of their largest magnitude, the tip within 21 um over
its 0.94 m travel, section angles within 0.001 deg (1e-6: 6.9e-6, 2.2 um; docs/fmu.md)."""


def arm_component(build: ArmBuild = ArmBuild(), name: str = "arm") -> Component:
    """The arm of an ArmBuild (the default: the seed's three sections) as a Component; the
    same ArmModel as ActuatedArm.from_build(build), the optimizer's plant. At most
    MAX_SECTIONS sections: more would take too long to generate and compile as an FMU."""
    if build.n_sections > MAX_SECTIONS:
        raise InputError("build.n_sections", build.n_sections,
                         f"at most {MAX_SECTIONS} sections (the FMU's generated code grows as "
                         "the cube of the sections: 6 take over 10 minutes to compile)")
    tunables = tunable_parameters(build)
    x = ca.SX.sym("x", 2 * build.n_sections * PAMS_PER_SECTION)
    u = ca.SX.sym("u", x.numel() // 2 + 1)
    p = ca.SX.sym("p", 1 + len(tunables))
    symbols = [p[1 + n] for n in range(len(tunables))]
    model = symbolic_arm(build, tunables, symbols)
    physical = ca.vertcat(*symbols)
    description = model.description
    n_q, n_s = model.n_q, description.n_sections
    acceleration = ca.SX.sym("a", n_q)
    q, qd = x[:n_q], x[n_q:]
    gauge = ca.vertcat(u[:n_q] - p[0], u[n_q])
    pams = [model.pams[k // PAMS_PER_SECTION] for k in range(n_q)]
    lengths = ca.vertcat(*[description.sections[k // PAMS_PER_SECTION].rest_length + q[k]
                           for k in range(n_q)])
    volumes = ca.vertcat(*[actuator_volume(pams[k], lengths[k]) for k in range(n_q)])
    volume_rates = ca.jtimes(volumes, q, qd)
    outputs = ca.vertcat(lengths, volumes, volume_rates,
                         model.pam_forces(q, gauge[:n_q], physical),
                         model.section_angles(q, physical), model.tip_position(q, physical),
                         ca.vec(model.tip_rotation(q, physical).T))
    checks = range_checks(tunables, symbols, x, u, p)
    checks += [(message, ca.Function(f"arm_check_{k}", [x, u, p], [function(x, gauge, physical)]))
               for k, (message, function) in enumerate(model.input_checks)]

    def pam_of_section(k):
        """'PAM j of section i' (1-based) of coordinate k."""
        return f"PAM {k % PAMS_PER_SECTION + 1} of section {k // PAMS_PER_SECTION + 1}"

    def pam_variables(label, unit, description_text, start=0.0, display=None, **bounds):
        return [Variable(f"{label}[{k + 1}]", unit, f"{description_text} of {pam_of_section(k)}",
                         start, display_unit=display, **bounds) for k in range(n_q)]

    bands = dead_bands(build.model())
    pressures = [P_ATM + bands[k] + DEFAULT_PRESSURES[k % PAMS_PER_SECTION] for k in range(n_q)]
    inputs = [Variable(f"p[{k + 1}]", "Pa", f"absolute pressure in {pam_of_section(k)}",
                       pressures[k], min=0.0, max=MAX_PRESSURE, display_unit="kPa")
              for k in range(n_q)]
    inputs.append(Variable("payload_mass", "kg", "tip payload mass",
                           build.description().payload_mass, min=0.0, display_unit="g"))
    section_outputs = (
        [Variable(f"theta[{i + 1}]", "rad", f"bending angle of section {i + 1}", 0.0,
                  display_unit="deg") for i in range(n_s)]
        + [Variable(f"phi[{i + 1}]", "rad", f"bending plane of section {i + 1}", 0.0,
                    display_unit="deg") for i in range(n_s)])
    tip = [Variable(f"tip_position[{k + 1}]", "m", f"tip position, base frame axis {'xyz'[k]}",
                    0.0, display_unit="mm") for k in range(3)]
    rotation = [Variable(f"tip_rotation[{r + 1},{c + 1}]", "1",
                         f"tip orientation matrix, row {r + 1} column {c + 1}", 0.0)
                for r in range(3) for c in range(3)]
    return Component(
        name=name,
        description=(f"{n_s}-section PAM arm ({description.pam_model} PAMs, damping "
                     f"{build.damping} N s/m by default; physical parameters tunable)"),
        parameters=[Variable("p_atm", "Pa", "ambient pressure", P_ATM, min=0.0, display_unit="kPa"),
                    *(t.variable for t in tunables)],
        inputs=inputs,
        outputs=(pam_variables("L", "m", "length", display="mm")
                 + pam_variables("V", "m3", "internal volume", display="cm3")
                 + pam_variables("dVdt", "m3/s", "internal volume rate")
                 + pam_variables("F", "N", "tension")
                 + section_outputs + tip + rotation),
        states=(pam_variables("q", "m", "length change", display="mm")
                + pam_variables("qd", "m/s", "length change rate", display="mm/s")),
        derivatives=ca.Function(f"{name}_ode", [x, u, p], [model.ode(x, gauge, physical)]),
        residual=ca.Function(f"{name}_residual", [x, u, p, acceleration],
                             [model.residual(x, gauge, acceleration, physical)]),
        outputs_fn=ca.Function(f"{name}_outputs", [x, u, p], [outputs]),
        checks=checks,
        documentation=__doc__,
        default_experiment=(0.0, 2.0, 1e-2),
        tolerance=SOLVER_TOLERANCE,
        states_are_outputs=True,
    )


@register("arm")
def _arm(**build) -> Component:
    """The N-section arm (default the seed's three sections); build keys of ArmBuild."""
    return arm_component(ArmBuild.from_keywords(build), name="arm")


@register("arm_section")
def _arm_section(**build) -> Component:
    """One bending section with its three PAMs and its divider, on a fixed base; build keys
    of ArmBuild but n_sections."""
    if "n_sections" in build:
        raise InputError("build.n_sections", build["n_sections"],
                         "no value: arm_section is one section (use component 'arm')")
    return arm_component(ArmBuild.from_keywords({**build, "n_sections": 1}), name="arm_section")
