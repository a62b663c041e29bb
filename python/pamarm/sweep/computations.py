"""The computations a sweep point runs: plain functions of SI keyword inputs returning flat dicts.

Beside each one is its planner (plan_<task>): called on the client with the same inputs for
every point before any point runs, it refuses a wrong point with an InputError and returns
the PointPlan (the outputs the point gives, with their SI units, and the files it reads).
pamarm.sweep.tasks registers each pair as a named task with the Input of every input.
"""

import hashlib
import json
import tempfile
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..pam import metrics
from ..pam.presets import load_preset
from .tasks import PointPlan

PAM_METRICS_OUTPUTS = {"kind": None, "blocked_force": "N", "free_length": "m",
                       "free_stroke": "1", "cycle_work": "J", "max_internal_volume": "m3",
                       "cycle_efficiency": "1", "work_density": "J/m3"}


def _pam(preset: str, thickness_ratio: float | None, overrides: dict):
    """The preset's PamParameters with the overrides (validated by PamParameters)."""
    pam = load_preset(preset).replace(**overrides)
    if thickness_ratio is not None:
        pam = pam.replace(bladder_thickness=thickness_ratio * pam.outer_radius)
    return pam


def plan_pam_metrics(preset: str, pressure: float, model: str = "force_balance",
                     thickness_ratio: float | None = None, **overrides) -> PointPlan:
    """A known preset and model, and a geometry the PAM accepts (bladder thinner than
    the radius, ...)."""
    from ..pam.models import MODELS

    if model not in MODELS:
        raise InputError("model", model, f"one of {', '.join(MODELS)}")
    _pam(preset, thickness_ratio, overrides)
    return PointPlan(PAM_METRICS_OUTPUTS)


def pam_metrics(preset: str, pressure: float, model: str = "force_balance",
                thickness_ratio: float | None = None, **overrides) -> dict:
    """Seed Sec. 3.4 metrics of a preset PAM at one gauge pressure, with its geometry
    overridden (braid angle for Figs. 3.16-3.21, t0/R0 for Figs. 2.14-2.15)."""
    result = metrics.summary(_pam(preset, thickness_ratio, overrides), pressure, model)
    return {k: v for k, v in result.items() if k not in ("preset", "model", "pressure")}


@lru_cache(maxsize=16)
def _arm_model(n_sections: int, ossicles: bool, buckling: bool, slack: bool, contact: bool):
    """One ArmModel per arm variant and worker process (building it costs more than a solve)."""
    from ..arm.build import ArmBuild

    return ArmBuild(n_sections, damping=0.0, ossicles=ossicles, buckling=buckling, slack=slack,
                    contact=contact).model()


def plan_arm_statics(pressure: float, active_pam: int = 0, payload: float = 0.0,
                     n_sections: int = 3, ossicles: bool = True, buckling: bool = True,
                     slack: bool = True, contact: bool = True) -> PointPlan:
    """A PAM index within the arm's PAMs; one bending angle per section."""
    from ..arm.description import PAMS_PER_SECTION

    n_pams = PAMS_PER_SECTION * n_sections
    if active_pam >= n_pams:
        raise InputError("active_pam", active_pam,
                         f"a PAM index 0..{n_pams - 1} (0-based; {PAMS_PER_SECTION} PAMs per "
                         f"section, {n_sections} section{'s' if n_sections > 1 else ''})")
    return PointPlan({"tip_x": "m", "tip_y": "m", "tip_z": "m",
                      **{f"theta_{i + 1}": "rad" for i in range(n_sections)},
                      "stable": None, "min_stiffness": "N/m"})


def arm_statics(pressure: float, active_pam: int = 0, payload: float = 0.0,
                n_sections: int = 3, ossicles: bool = True, buckling: bool = True,
                slack: bool = True, contact: bool = True) -> dict:
    """Equilibrium of the seed's arm with one PAM at a gauge pressure (Seed Secs. 5.4, 6.3):
    tip position, bending angle per section and the stability verdict."""
    from ..arm.statics import forward_statics

    model = _arm_model(n_sections, ossicles, buckling, slack, contact)
    pressures = np.zeros(model.n_q)
    pressures[active_pam] = pressure
    solution = forward_statics(model, pressures, payload)
    result = {f"tip_{axis}": float(v) for axis, v in zip("xyz", solution.tip)}
    result.update({f"theta_{i + 1}": float(t) for i, t in enumerate(solution.theta)})
    result.update(stable=bool(solution.stable), min_stiffness=float(solution.min_stiffness))
    return result


def plan_arm_workspace(**inputs) -> PointPlan:
    """Every input is checked by its Input; the outputs are the same for every point."""
    return PointPlan({"area": "m2", "unconverged": "1", "tip_points": "1"})


def arm_workspace(payload: float = 0.0, ossicles: bool = True, n_sections: int = 3,
                  n_steps: int = 8, shrink: float | None = None, buckling: bool = True,
                  slack: bool = True, contact: bool = True) -> dict:
    """Bounded planar workspace of all one-active-PAM combinations (Seed Sec. 6.3.2)."""
    from ..arm.workspace import SEED_SHRINK, workspace

    space = workspace(_arm_model(n_sections, ossicles, buckling, slack, contact), payload,
                      n_steps=n_steps,
                      shrink=SEED_SHRINK if shrink is None else shrink, ossicles=ossicles)
    return {"area": space.area, "unconverged": space.unconverged,
            "tip_points": int(len(space.points))}


def _scenario_for(scenario: str, settings: dict):
    """The scenario file with the point's set.<key> overrides applied."""
    from ..scenarios.spec import load_scenario
    from .tasks import SETTING_PREFIX

    base = load_scenario(scenario)
    if base.variant_keys:
        raise InputError("scenario", scenario, "a scenario without [variants] (the sweep varies it)")
    overrides = {k[len(SETTING_PREFIX):]: v for k, v in settings.items()}
    return base.override(overrides, "sweep") if overrides else base


def plan_cosim(scenario: str, stop_time: float | None = None, **settings) -> PointPlan:
    """The scenario loads with the point's set.<key> overrides and stops after it starts.
    Outputs: the final value of every recorded signal (patterns, as [outputs] signals
    names them; their units are the FMUs'); reads: the scenario file, its FMU and CSV files."""
    from ..scenarios.spec import OPTIMAL_PLAYBACK

    variant = _scenario_for(scenario, settings)
    if stop_time is not None and not stop_time > variant.master["start_time"]:
        raise InputError("stop_time", stop_time,
                         f"a time after the scenario's start_time {variant.master['start_time']:g} s")
    units = [c.name for c in variant.components] + [b.name for b in variant.blocks]
    signals = variant.outputs["signals"] or [f"{unit}.*" for unit in units]
    fmus = [Path(c.fmu) for c in variant.components if c.fmu]
    tables = [Path(block.options[key]) for block in variant.blocks for key in ("file", "plan")
              if block.options.get(key, OPTIMAL_PLAYBACK) != OPTIMAL_PLAYBACK]
    return PointPlan({**{f"final.{signal}": None for signal in signals},
                      "complete": None, "shipped_fmus": "1"},
                     reads=tuple(p.resolve() for p in [variant.path, *fmus, *tables]))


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
    signal ("final.<signal>"), whether the run completed, how many FMUs came shipped, and
    the signals' units ("units", the FMUs' own; pamarm.sweep.runner.OUTPUT_UNITS)."""
    from ..scenarios.runner import run_scenario

    variant = _scenario_for(scenario, settings)
    used = _use_shipped(variant, shipped or {})
    with tempfile.TemporaryDirectory() as folder:
        (_, result, _), = run_scenario(variant, folder, plots=False, echo=lambda *a: None,
                                       stop_time=stop_time)
    final = result.frame.iloc[-1]
    values = {f"final.{name}": float(value) for name, value in final.items()
              if isinstance(value, (int, float, np.floating))}
    units = {f"final.{name}": unit for name, unit in result.frame.attrs.get("units", {}).items()
             if f"final.{name}" in values and unit}
    return {**values, "complete": bool(result.complete), "shipped_fmus": used, "units": units}


@lru_cache(maxsize=4)
def _reach_problem(n_sections: int, intervals: int, objective: str):
    """One collocation NLP per arm and discretization and worker process (built once), on
    the arm FMU's default build."""
    from ..arm.build import ArmBuild
    from ..optimize import ReachProblem
    from ..plant import ActuatedArm

    plant = ActuatedArm.from_build(ArmBuild(n_sections))
    return ReachProblem(plant, intervals, objective=objective)


def plan_reach_optimum(tip_x: float, tip_y: float, tip_z: float, duration: float = 2.0,
                       n_sections: int = 3, intervals: int = 50,
                       objective: str = "effort") -> PointPlan:
    """A known objective; one final gauge pressure per PAM."""
    from ..arm.description import PAMS_PER_SECTION
    from ..optimize.ocp import OBJECTIVES

    if objective not in OBJECTIVES:
        raise InputError("objective", objective, f"one of {', '.join(OBJECTIVES)}")
    pressures = {f"p_gauge_{k + 1}": "Pa" for k in range(PAMS_PER_SECTION * n_sections)}
    return PointPlan({"tip_error": "m", "iterations": "1", "solve_seconds": "s",
                      "air_mass": "kg", **pressures})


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
