"""Force-map CSV reader: units from column names, header keys, overrides, one-line errors."""

import numpy as np
import pytest

from pamarm.errors import InputError, PamarmError
from pamarm.pam.force_map import festo_force_map_path, read_force_map

FESTO = festo_force_map_path()


def write(tmp_path, text, name="map.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_festo_file_reads_header_and_si_columns():
    data = read_force_map(FESTO)
    assert data.rest_length == pytest.approx(0.296)
    assert data.inner_diameter == pytest.approx(0.020)
    assert len(data.pressure) == 126 and len(data.pressures) == 21
    assert data.max_force == pytest.approx(1653.5)
    # the file's contraction column agrees with 1 - L/L0 (the reader checks it)
    assert np.allclose(data.contraction[:6], [0, 0.047297, 0.097973, 0.155405, 0.199324, 0.25],
                       atol=1e-6)


def test_units_in_column_names_convert_to_si(tmp_path):
    path = write(tmp_path, "# rest_length_mm=200\n# outer_diameter=1cm\n"
                           "pressure_kPa,contraction_percent,force_lbf\n100,10,2\n")
    data = read_force_map(path)
    assert data.pressure[0] == pytest.approx(1e5)
    assert data.length[0] == pytest.approx(0.18)
    assert data.force[0] == pytest.approx(2 * 4.4482216152605)
    assert data.outer_diameter == pytest.approx(0.01)


def test_override_rest_length_recomputes_contraction(tmp_path):
    path = write(tmp_path, "# rest_length_m=0.2\npressure_psi,length_mm,force_N\n10,180,5\n")
    assert read_force_map(path).contraction[0] == pytest.approx(0.1)
    assert read_force_map(path, rest_length=0.3).contraction[0] == pytest.approx(0.4)
    absolute = write(tmp_path, "# rest_length_m=0.2\n# pressure_reference=absolute\n"
                               "pressure_Pa,length_m,force_N\n201325,0.2,5\n", "abs.csv")
    assert read_force_map(absolute).pressure[0] == pytest.approx(1e5)


def test_loading_unloading_average_to_f_avg(tmp_path):
    path = write(tmp_path, "# rest_length_m=0.1\npressure_kPa,length_m,force_N,direction\n"
                           "100,0.10,12,loading\n100,0.09,6,loading\n"
                           "100,0.10,8,unloading\n100,0.09,4,unloading\n")
    data = read_force_map(path)
    assert list(data.direction) == ["loading", "loading", "unloading", "unloading"]
    mean = data.averaged()
    assert mean.direction is None
    assert np.allclose(mean.length, [0.09, 0.10]) and np.allclose(mean.force, [5.0, 10.0])


@pytest.mark.parametrize("body, fragment", [
    ("pressure_kPa,length_m,force_N\nnan,0.2,1\n", ":3:pressure_kPa='nan'"),
    ("pressure_kPa,length_m,force_N\n100,-0.2,1\n", ":3:length_m='-0.2'"),
    ("pressure_kPa,length_m,force_N\n100,0.2,abc\n", ":3:force_N='abc'"),
    ("pressure_kPa,length_m,force_N\n100,0.2\n", ":3="),
    ("pressure_kPa,length_m,torque_Nm\n100,0.2,1\n", "column 3='torque_Nm'"),
    ("pressure_furlong,length_m,force_N\n100,0.2,1\n", "pressure_furlong"),
    ("pressure_kPa,length_m,force_N,direction\n100,0.2,1,sideways\n", ":3:direction='sideways'"),
    ("pressure_kPa,length_m,contraction,force_N\n100,0.18,0.5,1\n", ":3:contraction=0.5"),
])
def test_malformed_entries_name_file_line_column_value(tmp_path, body, fragment):
    path = write(tmp_path, "# rest_length_m=0.2\n" + body)
    with pytest.raises(InputError) as caught:
        read_force_map(path)
    message = str(caught.value)
    assert "\n" not in message and str(path) in message and fragment in message


def test_missing_columns_and_rest_length_are_reported(tmp_path):
    with pytest.raises(PamarmError, match="missing column"):
        read_force_map(write(tmp_path, "# rest_length_m=0.2\npressure_kPa,force_N\n1,2\n"))
    with pytest.raises(PamarmError, match="rest length"):
        read_force_map(write(tmp_path, "pressure_kPa,length_m,force_N\n1,0.2,2\n", "b.csv"))
