"""The top-level `pamarm` entry: --version, and a command stopped from outside (Ctrl-C, a
closed pipe) ends without a traceback.

Each test runs the installed console script in a subprocess, as a user would: SIGINT
during a structure search (IPOPT inside CasADi, which catches Ctrl-C itself) must give
exit 130 and the one line "pamarm: interrupted"; `pamarm ... --json | head -1` must end
quietly however much output is left unread.
"""

import signal
from importlib.metadata import version
import subprocess
import sys
import time
from pathlib import Path

from pamarm.pam.force_map import festo_force_map_path

PAMARM = Path(sys.executable).with_name("pamarm")
"""The console script installed beside this interpreter (what a user runs)."""


def test_ctrl_c_during_a_search_exits_130_without_a_traceback():
    # The search of the shipped map runs about 10 s (16 IPOPT fits); 3 s in, it is past the
    # imports and inside the grid or a fit, both of which must answer Ctrl-C.
    process = subprocess.Popen([str(PAMARM), "pam", "search", str(festo_force_map_path())],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(3.0)
    assert process.poll() is None, "the search ended before it could be interrupted"
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert "Traceback" not in err
    assert err.splitlines()[-1].startswith("pamarm: interrupted")
    assert out == ""


def test_a_closed_pipe_ends_quietly():
    # 300 pressures give about 120 kB of JSON, more than a pipe holds, so pamarm is still
    # writing when head exits after its first line.
    pressures = ",".join(f"{p}kPa" for p in range(1, 601, 2))
    command = (f"'{PAMARM}' pam metrics --preset small_contractile_1cm "
               f"--pressure {pressures} --json | head -1; echo \"status ${{PIPESTATUS[0]}}\" >&2")
    result = subprocess.run(["bash", "-c", command], capture_output=True, text=True, timeout=120)
    assert result.stdout == "[\n"
    assert "Traceback" not in result.stderr
    assert result.stderr.strip() in ("status 0", "status 141"), result.stderr


def test_version_is_the_installed_package_version():
    result = subprocess.run([str(PAMARM), "--version"], capture_output=True, text=True)
    assert result.returncode == 0
    assert result.stdout == f"pamarm {version('pamarm')}\n"
