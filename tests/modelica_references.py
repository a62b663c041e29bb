"""CasADi references of the Modelica examples shared by the pymoca and rumoca tests."""

import casadi as ca

from pamarm.components.pneumatics import (chamber_component, proportional_valve_component,
                                          regulated_supply_component)
from pamarm.pam.presets import load_preset
from pamarm.pneumatics.chamber import ChamberParameters

PAM_ISOMETRIC_PRESET = "small_contractile_1cm"
PAM_ISOMETRIC_STATES = ["valve.spool", "chamber.pressure", "chamber.gained_mass",
                        "supply.delivered_mass"]
"""The states of PAMArm.Examples.PAMIsometric, in the order of pam_isometric_rhs."""


def pam_isometric_rhs():
    """(rhs(x), pam, L) of PAMIsometric from the CasADi components: a regulated supply, a
    fully open valve and the chamber of a PAM held at 95 % of its rest length;
    x = PAM_ISOMETRIC_STATES."""
    pam = load_preset(PAM_ISOMETRIC_PRESET)
    valve, supply = proportional_valve_component(), regulated_supply_component()
    chamber = chamber_component(ChamberParameters(pam=pam))
    pv, ps, pc = (c.start_vectors()[2] for c in (valve, supply, chamber))
    length = 0.95 * pam.rest_length
    p_supply = float(supply.outputs_fn([0.0], [0.0], ps)[0])

    def rhs(x):
        spool, pressure, gained = x[0], x[1], x[2]
        ports = ca.vertcat(1.0, p_supply, pressure)
        flows = valve.outputs_fn(spool, ports, pv)
        dchamber = chamber.derivatives(ca.vertcat(pressure, gained),
                                       ca.vertcat(flows[1], length, 0.0), pc)
        return ca.vertcat(valve.derivatives(spool, ports, pv), dchamber, flows[0])

    return rhs, pam, length
