"""Optimal pressure trajectories: valve commands that bring the arm to a target pose."""

from .export import concatenate, plot_trajectory, write_commands, write_frame
from ..arm.dynamics import DEFAULT_DAMPING
from .ocp import OBJECTIVES, OptimalTrajectory, ReachProblem, ReachTarget
from .quasistatic import QuasiStaticReach, equilibrium_residual, pressure_loop_step
from .equilibrium import EquilibriumReach

FORMULATIONS = {"collocation": ReachProblem, "quasi-static": QuasiStaticReach,
                "equilibrium": EquilibriumReach}
"""The reach formulations by name (a scenario's optimization.formulation, `pamarm optimize
--formulation`): each takes (plant, intervals, compiled=, progress=) and solves ReachTargets."""

__all__ = ["DEFAULT_DAMPING", "EquilibriumReach", "FORMULATIONS", "OBJECTIVES", "OptimalTrajectory",
           "QuasiStaticReach", "ReachProblem", "ReachTarget", "concatenate",
           "equilibrium_residual", "plot_trajectory", "pressure_loop_step", "write_commands",
           "write_frame"]
