"""The arm's part of the characterization report: PNG figures and CSV tables in one folder.

arm_report(out_dir) runs the seed's arm experiments in simulation (Ch. 5 Figs. 5.7-5.8,
Ch. 6 Figs. 6.9-6.11) and writes their pictures; the PAM report (pamarm.pam.report) can
call it to append the arm figures.
"""

from pathlib import Path

import numpy as np

from .description import default_arm
from .dynamics import SEED_PHYSICS, ArmModel
from .experiments import bending_experiment, pressure_for_angle, seed_comparison
from .plots import plot_area_ratio, plot_arm, plot_pressure_angle, plot_workspace
from .statics import forward_statics

EXAMPLE_PRESSURES = (0.0, 0.0, 200e3, 0.0, 150e3, 0.0, 100e3, 0.0, 0.0)
"""Gauge pressures (Pa) of the example pose: one active PAM per section."""


def arm_report(out_dir, *, n_steps: int = 6) -> list:
    """Write the arm figures and tables into out_dir; return the paths written.

    arm_pose.png (three-section arm at EXAMPLE_PRESSURES, 110 g), pressure_angle.png and
    pressure_angle.csv (Ch. 5 experiment), pressure_for_angle.csv, workspace.png (0 and
    250 g, with and without ossicles), workspace_area_ratio.png and .csv (Fig. 6.11),
    seed_comparison.csv (the Ch. 5 calibration and Ch. 6 validation table).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    arm = default_arm(3)
    paths = []
    pose = forward_statics(ArmModel(arm, **SEED_PHYSICS), EXAMPLE_PRESSURES, payload=0.11)
    paths.append(plot_arm(arm, pose.q, out / "arm_pose.png",
                          title="Three-section arm, 110 g, one active PAM per section"))
    curves = bending_experiment()
    curves.to_csv(out / "pressure_angle.csv", index=False)
    pressure_for_angle(curves, np.arange(5.0, 55.0, 5.0)).to_csv(
        out / "pressure_for_angle.csv", index=False)
    paths += [out / "pressure_angle.csv", out / "pressure_for_angle.csv",
              plot_pressure_angle(curves, out / "pressure_angle.png",
                                  title="One section, one PAM (Figs. 5.7-5.8)")]
    comparison, validation = seed_comparison(arm, n_steps=n_steps)
    comparison.to_csv(out / "seed_comparison.csv", index=False)
    paths.append(out / "seed_comparison.csv")
    table, spaces = validation["table"], validation["workspaces"]
    table.to_csv(out / "workspace_area_ratio.csv", index=False)
    shown = [ws for ws in spaces if ws.payload in (0.0, 0.25)]
    paths += [out / "workspace_area_ratio.csv",
              plot_area_ratio(table, out / "workspace_area_ratio.png"),
              plot_workspace(shown, out / "workspace.png", title="Workspace (Figs. 6.9-6.10)")]
    return [Path(p) for p in paths]
