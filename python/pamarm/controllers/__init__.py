"""Linearization of the actuated arm and controllers designed on it with python-control.

linearize: equilibria (inverse/forward statics, closed valves) and the linear StateSpace;
design: per-PAM pressure PID and a discrete tip LQR with integral action, with reports;
inversion + cascade: flow-inversion pressure loops under a tip LQR on pressure set points;
following: the model-following pressure loop (the chambers follow the set-point model);
discrete: the controllers as plain Python objects (step(measurement, reference));
mpc (+ box_qp, targets): nonlinear MPC by real-time iterations on pressure set points;
simulation: a sampled-data closed loop on the nonlinear plant; block: co-simulation blocks.
"""

from .block import ControllerBlock, MpcBlock
from .cascade import (CascadeDesign, CascadeLoop, TipCascade, cascade_loop, cascade_report,
                      design_cascade)
from .design import (LqrDesign, PidGains, design_lqr, loop_margins, lqr_report, pid_report,
                     pressure_loop_plant, pressure_pid, tune_pressure_pid)
from .discrete import COMMAND_LIMIT, PressurePid, TipLqr
from .feedforward import Feedforward, TrackingCascade
from .following import ModelFollowingLoop
from .inversion import PressureInversion
from .linearize import Equilibrium, PayloadPlant, equilibrium, linearize, pam_labels, state_names
from .mpc import MpcSettings, RtiMpc
from .simulation import closed_loop
from .targets import CircleTarget, PlannedPath

__all__ = ["COMMAND_LIMIT", "CascadeDesign", "CascadeLoop", "CircleTarget", "Feedforward",
           "ModelFollowingLoop", "MpcBlock", "MpcSettings", "PlannedPath", "PressureInversion", "RtiMpc",
           "TipCascade", "TrackingCascade",
           "cascade_loop", "cascade_report", "design_cascade", "ControllerBlock", "Equilibrium", "LqrDesign", "PayloadPlant", "PidGains",
           "PressurePid", "TipLqr", "closed_loop", "design_lqr", "equilibrium", "linearize",
           "loop_margins", "lqr_report", "pam_labels", "pid_report", "pressure_loop_plant", "pressure_pid",
           "state_names", "tune_pressure_pid"]
