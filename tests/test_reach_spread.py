"""The collocation reach on a spread target that the blend guess does not solve
(docs/design/optimize.md, Sixth pass): the arm FMU's three-section arm with the seed's
physics (slack PAMs, the ossicle stack's contact), the benchmark's 2 s reach at 50 x 2."""

import numpy as np
import pytest

from pamarm.arm.build import ArmBuild
from pamarm.arm.workspace import spread_targets
from pamarm.optimize import ReachProblem, ReachTarget
from pamarm.plant import ActuatedArm

HARDEST = 0
"""The 79 mm near reach, the first of benchmarks/bench_optimize.py's 20 spread targets: from
the blend its cold solve stops at IPOPT's iteration limit (docs/optimize.md, Missing); from
the quasi-static plan it converges (259 iterations in the benchmark)."""


@pytest.fixture(scope="module")
def plant():
    return ActuatedArm.from_build(ArmBuild())


def test_the_hardest_spread_target_converges_from_the_quasi_static_plan(plant):
    kind, tip = spread_targets(plant.model, HARDEST + 1, payload=plant.payload)[HARDEST]
    assert kind == "near"
    problem = ReachProblem(plant, 50, 2)
    trajectory = problem.solve(ReachTarget(tuple(tip), duration=2.0))
    assert trajectory.success and trajectory.tip_error < 1e-6
    layout = problem.layout
    final = trajectory.states[-1]
    assert np.max(np.abs(final[layout.qd])) < 1e-6
    assert np.allclose(final[layout.p], trajectory.commands[-1], rtol=0, atol=1.0)
