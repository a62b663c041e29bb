"""Ctrl-C during `pamarm run` (issue 18): the rows recorded so far are written and marked
incomplete, the last line says what finished and where, exit 130 without a traceback.

The installed console script runs the three-section motion scenario for 1000 s (about a
minute of stepping) in a subprocess; SIGINT goes to it once its progress bar shows steps
done (the scenario's step is 1 ms).
"""

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from pamarm.cosim.recorder import read_results

PAMARM = Path(sys.executable).with_name("pamarm")
"""The console script installed beside this interpreter (what a user runs)."""
SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "three_section_motions.toml"
STOP_TIME = 1000.0
"""Simulated seconds asked for: far more than the run reaches before the signal."""


def _collect(stream, chunks: list) -> None:
    """Append everything the stream gives to `chunks` until it closes (a reader thread:
    tqdm writes its bar without newlines, so lines cannot be waited for)."""
    while True:
        data = os.read(stream.fileno(), 4096)
        if not data:
            return
        chunks.append(data)


def test_ctrl_c_during_a_run_keeps_the_rows_marked_incomplete(tmp_path):
    out = tmp_path / "out"
    process = subprocess.Popen(
        [str(PAMARM), "run", str(SCENARIO), "--variants", "0", "--stop-time", f"{STOP_TIME:g}s",
         "--no-plots", "--progress", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        # a test runner started in the background may ignore SIGINT; its children would too
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    chunks = []
    reader = threading.Thread(target=_collect, args=(process.stderr, chunks), daemon=True)
    reader.start()
    deadline = time.monotonic() + 300.0    # FMUs not yet cached are built first (~80 s)
    stepping = re.compile(rb"[1-9][0-9]*/%d " % int(STOP_TIME * 1000))   # tqdm: "4000/1000000 [..."
    while not stepping.search(b"".join(chunks)):
        assert process.poll() is None, b"".join(chunks).decode()
        assert time.monotonic() < deadline, "the run did not start stepping"
        time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    process.wait(timeout=120)
    reader.join(timeout=10)
    stderr = b"".join(chunks).decode()
    lines = stderr.splitlines()
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr
    last = lines[-1]
    assert last.startswith("pamarm: interrupted (0/1 run(s) finished, written to ")
    assert "v00_list13_0g stopped at t=" in last and "v00_list13_0g.incomplete" in last

    marker = out / "v00_list13_0g.incomplete"
    assert marker.read_text().startswith("interrupted (Ctrl-C) at t=")
    for path in (out / "v00_list13_0g.csv", out / "v00_list13_0g.parquet"):
        frame = read_results(path)
        assert frame.attrs["complete"] is False
        assert frame.attrs["error"].startswith("interrupted (Ctrl-C)")
        assert len(frame) > 1 and 0.0 < frame["time"].iloc[-1] < STOP_TIME
        assert not frame.isna().to_numpy().any()
