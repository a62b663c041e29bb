"""The computations a sweep point runs: plain functions of SI keyword inputs returning flat dicts.

pamarm.sweep.tasks registers each one as a named task with the dimension of every input.
"""

import hashlib
import json
import tempfile
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..pam import metrics
from ..pam.presets import load_preset


def pam_metrics(preset: str, pressure: float, model: str = "force_balance",
                thickness_ratio: float | None = None, **overrides) -> dict:
    """Seed Sec. 3.4 metrics of a preset PAM at one gauge pressure, with its geometry
    overridden (braid angle for Figs. 3.16-3.21, t0/R0 for Figs. 2.14-2.15)."""
    pam = load_preset(preset).replace(**overrides)
    if thickness_ratio is not None:
        pam = pam.replace(bladder_thickness=thickness_ratio * pam.outer_radius)
    result = metrics.summary(pam, pressure, model)
    return {k: v for k, v in result.items() if k not in ("preset", "model", "pressure")}


@lru_cache(maxsize=16)
def _arm_model(n_sections: int, ossicles: bool, buckling: bool):
    """One ArmModel per arm variant and worker process (building it costs more than a solve)."""
    from ..arm.build import ArmBuild

    return ArmBuild(n_sections, damping=0.0, ossicles=ossicles, buckling=buckling).model()


def arm_statics(pressure: float, active_pam: int = 0, payload: float = 0.0,
                n_sections: int = 3, ossicles: bool = True, buckling: bool = True) -> dict:
    """Equilibrium of the seed's arm with one PAM at a gauge pressure (Seed Secs. 5.4, 6.3):
    tip position, bending angle per section and the stability verdict."""
    from ..arm.statics import forward_statics
    from ..errors import InputError

    model = _arm_model(n_sections, ossicles, buckling)
    if not 0 <= active_pam < model.n_q:
        raise InputError("active_pam", active_pam, f"a PAM index 0..{model.n_q - 1}")
    pressures = np.zeros(model.n_q)
    pressures[active_pam] = pressure
    solution = forward_statics(model, pressures, payload)
    result = {f"tip_{axis}": float(v) for axis, v in zip("xyz", solution.tip)}
    result.update({f"theta_{i + 1}": float(t) for i, t in enumerate(solution.theta)})
    result.update(stable=bool(solution.stable), min_stiffness=float(solution.min_stiffness))
    return result


def arm_workspace(payload: float = 0.0, ossicles: bool = True, n_sections: int = 3,
                  n_steps: int = 8, shrink: float | None = None, buckling: bool = True) -> dict:
    """Bounded planar workspace of all one-active-PAM combinations (Seed Sec. 6.3.2)."""
    from ..arm.workspace import SEED_SHRINK, workspace

    space = workspace(_arm_model(n_sections, ossicles, buckling), payload, n_steps=n_steps,
                      shrink=SEED_SHRINK if shrink is None else shrink, ossicles=ossicles)
    return {"area": space.area, "unconverged": space.unconverged,
            "tip_points": int(len(space.points))}


def _scenario_for(scenario: str, settings: dict):
    """The scenario file with the point's set.<key> overrides applied."""
    from ..errors import InputError
    from ..scenarios.spec import load_scenario
    from .tasks import SETTING_PREFIX

    base = load_scenario(scenario)
    if base.variant_keys:
        raise InputError("scenario", scenario, "a scenario without [variants] (the sweep varies it)")
    overrides = {k[len(SETTING_PREFIX):]: v for k, v in settings.items()}
    return base.override(overrides, "sweep") if overrides else base


def plan_cosim(scenario: str, stop_time: float | None = None, **settings):
    """Check a cosim point on the client (the scenario loads with its set.<key> overrides)
    and list what it reads: the scenario file, its FMU files and its CSV files."""
    from ..scenarios.spec import OPTIMAL_PLAYBACK
    from .tasks import PointPlan

    variant = _scenario_for(scenario, settings)
    fmus = [Path(c.fmu) for c in variant.components if c.fmu]
    tables = [Path(block.options[key]) for block in variant.blocks for key in ("file", "plan")
              if block.options.get(key, OPTIMAL_PLAYBACK) != OPTIMAL_PLAYBACK]
    return PointPlan(reads=tuple(p.resolve() for p in [variant.path, *fmus, *tables]))


def _fmu_key(component) -> str:
    """Identity of a registry component's FMU: name, FMI version and build keywords."""
    text = json.dumps([component.component, component.fmi_version, component.build],
                      sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def ship_fmus(spec) -> dict:
    """Build (cached) every FMU the sweep's points need, once, on the client; the bytes go
    to the workers, which then never build."""
    from ..scenarios.runner import fmu_paths

    shipped = {}
    for point in spec.points:
        inputs = spec.inputs(point)
        scenario = _scenario_for(inputs["scenario"],
                                 {k: v for k, v in inputs.items() if k.startswith("set.")})
        paths = fmu_paths(scenario)
        for component in scenario.components:
            if component.component is not None:
                shipped.setdefault(_fmu_key(component), Path(paths[component.name]).read_bytes())
    return shipped


def _use_shipped(scenario, shipped: dict) -> int:
    """Point the scenario's registry components at the shipped FMU files (written once per
    worker into its temporary folder); returns how many components use one."""
    folder = Path(tempfile.gettempdir()) / "pamarm-shipped-fmus"
    folder.mkdir(exist_ok=True)
    used = 0
    for component in scenario.components:
        key = _fmu_key(component) if component.component is not None else None
        if key in shipped:
            path = folder / f"{key}.fmu"
            if not path.is_file():
                temporary = folder / f".{key}.{np.random.randint(1 << 30)}.tmp"
                temporary.write_bytes(shipped[key])
                temporary.replace(path)
            component.fmu, component.component = str(path), None
            used += 1
    return used


def cosim_scenario(scenario: str, stop_time: float | None = None, shipped: dict | None = None,
                   **settings) -> dict:
    """Co-simulate a scenario with set.<key> overrides; the final value of every recorded
    signal ("final.<signal>"), whether the run completed, how many FMUs came shipped."""
    from ..scenarios.runner import run_scenario

    variant = _scenario_for(scenario, settings)
    used = _use_shipped(variant, shipped or {})
    with tempfile.TemporaryDirectory() as folder:
        (_, result, _), = run_scenario(variant, folder, plots=False, echo=lambda *a: None,
                                       stop_time=stop_time)
    final = result.frame.iloc[-1]
    values = {f"final.{name}": float(value) for name, value in final.items()
              if isinstance(value, (int, float, np.floating))}
    return {**values, "complete": bool(result.complete), "shipped_fmus": used}


@lru_cache(maxsize=4)
def _reach_problem(n_sections: int, intervals: int, objective: str):
    """One collocation NLP per arm and discretization and worker process (built once), on
    the arm FMU's default build."""
    from ..arm.build import ArmBuild
    from ..optimize import ReachProblem
    from ..plant import ActuatedArm

    plant = ActuatedArm.from_build(ArmBuild(n_sections))
    return ReachProblem(plant, intervals, objective=objective)


def reach_optimum(tip_x: float, tip_y: float, tip_z: float, duration: float = 2.0,
                  n_sections: int = 3, intervals: int = 50, objective: str = "effort") -> dict:
    """Optimal reach from the hanging arm to a tip position (pamarm.optimize): how well and
    how fast it solves, the air it takes and the final gauge pressures."""
    from ..optimize import ReachTarget

    problem = _reach_problem(n_sections, intervals, objective)
    trajectory = problem.solve(ReachTarget((tip_x, tip_y, tip_z), duration))
    final = trajectory.to_frame().iloc[-1]
    pressures = {f"p_gauge_{k + 1}": float(final[f"pam[{k + 1}].p_gauge"])
                 for k in range(problem.n)}
    return {"tip_error": trajectory.tip_error, "iterations": trajectory.iterations,
            "solve_seconds": trajectory.solve_seconds, "air_mass": trajectory.air_mass,
            **pressures}
