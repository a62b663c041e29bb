"""The collocation reach from the quasi-static plan on the spread target that the blend
guess does not solve (docs/design/optimize.md, Sixth pass): the arm FMU's three-section arm,
the benchmark's 2 s reach at 50 x 2."""

import numpy as np
import pytest

from pamarm.arm.build import ArmBuild
from pamarm.arm.workspace import spread_targets
from pamarm.optimize import ReachProblem, ReachTarget
from pamarm.plant import ActuatedArm

HARDEST = 9
"""The 235 mm boundary reach of benchmarks/bench_optimize.py's 20 spread targets: from the
blend its cold solve wanders through IPOPT's restoration phases for 300 static and 300
coupled iterations without converging."""


@pytest.fixture(scope="module")
def plant():
    return ActuatedArm.from_build(ArmBuild())


def test_the_hardest_spread_target_converges_from_the_quasi_static_plan(plant):
    kind, tip = spread_targets(plant.model, HARDEST + 1, payload=plant.payload)[HARDEST]
    assert kind == "boundary"
    problem = ReachProblem(plant, 50, 2)
    trajectory = problem.solve(ReachTarget(tuple(tip), duration=2.0))
    assert trajectory.success and trajectory.tip_error < 1e-6
    assert trajectory.iterations < 300          # the first start, no continuation
    layout = problem.layout
    final = trajectory.states[-1]
    assert np.max(np.abs(final[layout.qd])) < 1e-6
    assert np.allclose(final[layout.p], trajectory.commands[-1], rtol=0, atol=1.0)
