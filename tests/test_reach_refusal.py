"""Fast refusal of a target the arm cannot hold (issue 15, item 4): `pamarm optimize` and
`pamarm run` exit 2 with one line naming the target and the nearest reachable pose, found by
the inverse statics before the optimizer (casadi NLPs, scipy, pandas) is even imported."""

import subprocess
import sys
from pathlib import Path

import pytest

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "reach_target.toml"

PROBE = """
import sys
from pamarm.cli import main
status = main(sys.argv[1:])
print("imported:", "pamarm.optimize" in sys.modules, "pandas" in sys.modules)
sys.exit(status)
"""


@pytest.mark.parametrize("command", ["optimize", "run"])
@pytest.mark.parametrize("tip, expected", [
    ("[2.0, 0.0, 0.0]", "nearest reachable pose: tip="),
    ("[0.1, 0.03]", "three lengths"),
])
def test_unreachable_or_invalid_target_is_refused_before_the_optimizer(tmp_path, command, tip,
                                                                       expected):
    text = SCENARIO.read_text().replace("tip_position = [0.10, 0.03, 0.82]",
                                        f"tip_position = {tip}")
    assert text != SCENARIO.read_text()
    scenario = tmp_path / "far.toml"
    scenario.write_text(text)
    result = subprocess.run([sys.executable, "-c", PROBE, command, str(scenario), "--out",
                             str(tmp_path / "out")], capture_output=True, text=True)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1
    assert f"optimization.targets[0].tip_position={tip}" in lines[0] and expected in lines[0]
    assert result.stdout.strip() == "imported: False False"
