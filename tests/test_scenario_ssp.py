"""SSP export of a scenario, loaded by an independent importer (ecospy, FMI 2 CS), reproduces
the orchestrator's Jacobi run (ecos steps all FMUs in parallel on the values of time t)."""

import ctypes
import glob
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from pamarm.scenarios.runner import fmu_paths, run_scenario
from pamarm.pam.presets import load_preset
from pamarm.pneumatics.chamber import chamber_volume
from pamarm.scenarios.spec import load_scenario
from pamarm.scenarios.ssp import SSP_PARAMETER_SET, export_ssp

SCENARIO = """
[scenario]
name = "fill"
[master]
algorithm = "jacobi"
step = "1ms"
stop_time = "0.2s"
[components.supply]
component = "regulated_supply"
build = { pressure = "653.325kPa" }
[components.valve]
component = "proportional_valve"
[components.chamber]
component = "pam_chamber"
build = { preset = "small_contractile_1cm" }
start = { V_tubing = "2cm3" }
[blocks.cmd]
type = "constant"
value = 0.4
unit = "1"
[[connections]]
from = "cmd.value"
to = "valve.u"
[[connections]]
from = "supply.p"
to = "valve.p_supply"
[[connections]]
from = "chamber.p"
to = "valve.p_chamber"
[[connections]]
from = "valve.m_flow_chamber"
to = "chamber.m_flow"
[[connections]]
from = "valve.m_flow_supply"
to = "supply.m_flow"
"""


def ecospy():
    """Import ecospy with libtbb.so.12 (from the tbb wheel) preloaded."""
    libraries = glob.glob(str(Path(sys.prefix) / "lib" / "libtbb.so.12*"))
    if not libraries:
        pytest.skip("libtbb.so.12 (tbb wheel) not found")
    ctypes.CDLL(libraries[0], mode=ctypes.RTLD_GLOBAL)
    return pytest.importorskip("ecospy")


def test_exported_ssp_loaded_by_ecospy_reproduces_the_orchestrator(tmp_path):
    ecos = ecospy()
    path = tmp_path / "fill.toml"
    path.write_text(SCENARIO)
    scenario = load_scenario(path)
    archive = export_ssp(scenario, fmu_paths(scenario), tmp_path / "fill.ssp")
    with zipfile.ZipFile(archive) as handle:
        assert sorted(handle.namelist()) == ["SystemStructure.ssd", "resources/chamber.fmu",
                                             "resources/supply.fmu", "resources/valve.fmu"]
    frame = run_scenario(scenario, tmp_path / "out", plots=False, echo=lambda line: None)[0][1].frame
    simulation = ecos.EcosSimulation(step_size=1e-3, ssp_path=str(archive))
    simulation.init(parameter_set=SSP_PARAMETER_SET)
    rows = []
    for _ in range(200):
        simulation.step()
        rows.append([simulation.get_time(), simulation.get_real("chamber::p"),
                     simulation.get_real("chamber::V"), simulation.get_real("valve::spool_position")])
    simulation.terminate()
    ecos_rows = np.array(rows)
    ours = frame[["time", "chamber.p", "chamber.V", "valve.spool_position"]].to_numpy()[1:]
    assert ecos_rows[-1, 1] > 6e5 and ecos_rows[0, 3] < 0.4 < ecos_rows[-1, 3] + 1e-9  # filled, spool moved
    rest = load_preset("small_contractile_1cm")
    assert ours[0, 2] == pytest.approx(chamber_volume(rest, rest.rest_length, 2e-6, 0.0), rel=1e-9)  # V_tubing set
    assert np.allclose(ecos_rows[:, 0], ours[:, 0], atol=1e-9)
    for column in (1, 2, 3):
        assert np.max(np.abs(ecos_rows[:, column] - ours[:, column])) <= 1e-9 * np.max(np.abs(ours[:, column]))
