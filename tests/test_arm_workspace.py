"""Workspace of the arm: hull areas, symmetry of the 27 motions, ossicle area ratio."""

import numpy as np
import pytest
import shapely

from pamarm.arm import default_arm
from pamarm.arm.dynamics import ArmModel
from pamarm.arm.experiments import (ossicle_area_ratio, representative_combinations,
                                    with_ossicles)
from pamarm.arm.workspace import (bounded_region, combinations, planar_projection, tip_trace,
                                  workspace)
from pamarm.errors import InputError


def test_bounded_region_of_a_filled_square_and_an_l_shape():
    grid = np.array([(x, y) for x in np.linspace(0, 1, 21) for y in np.linspace(0, 1, 21)])
    assert bounded_region(grid, 0.0).area == pytest.approx(1.0)
    assert bounded_region(grid, 0.5).area == pytest.approx(1.0)
    ell = grid[(grid[:, 0] <= 0.5) | (grid[:, 1] <= 0.5)]
    convex = bounded_region(ell, 0.0).area
    concave = bounded_region(ell, 0.9).area
    assert convex == pytest.approx(shapely.MultiPoint(ell).convex_hull.area)
    assert concave < convex
    assert concave == pytest.approx(0.75, abs=0.03)        # the L itself


def test_bounded_region_rejects_a_bad_shrink_and_tolerates_few_points():
    with pytest.raises(InputError, match="shrink=1.5"):
        bounded_region(np.zeros((5, 2)), 1.5)
    assert bounded_region(np.zeros((2, 2))).area == 0.0


def test_planar_projection_is_perpendicular_to_gravity():
    points = np.array([[1.0, 2.0, 3.0], [-1.0, 0.5, 7.0]])
    flat = planar_projection(points, (0.0, 0.0, 9.81))
    assert np.linalg.norm(flat, axis=1) == pytest.approx(np.linalg.norm(points[:, :2], axis=1))
    tilted = planar_projection(points, (9.81, 0.0, 0.0))
    assert np.linalg.norm(tilted, axis=1) == pytest.approx(np.linalg.norm(points[:, 1:], axis=1))
    with pytest.raises(InputError, match="gravity"):
        planar_projection(points, (0.0, 0.0, 0.0))


def test_27_combinations_fall_into_the_seeds_five_tests():
    assert len(combinations(3)) == 27
    assert len(set(combinations(3))) == 27
    assert len(representative_combinations(default_arm(3))) == 5
    with pytest.raises(InputError, match="n_sections=0"):
        combinations(0)


@pytest.fixture(scope="module")
def arm():
    return ArmModel(default_arm(3))


def test_rotated_motion_traces_the_rotated_path(arm):
    """PAM j -> j+1 in every section is the same motion turned by 120 deg about z."""
    trace, failed = tip_trace(arm, (0, 2, 1), payload=0.11, n_steps=4)
    turned, failed_turned = tip_trace(arm, (1, 0, 2), payload=0.11, n_steps=4)
    assert failed == failed_turned == 0
    c, s = np.cos(2 * np.pi / 3), np.sin(2 * np.pi / 3)
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    assert turned == pytest.approx(trace @ rotation.T, abs=1e-9)
    assert np.ptp(trace[:, 0]) > 0.05          # the tip really moves


def test_workspace_area_is_positive_and_ossicles_do_not_shrink_it():
    table, spaces = ossicle_area_ratio(default_arm(3), [0.0, 0.25], n_steps=4)
    assert all(space.unconverged == 0 for space in spaces if space.ossicles)
    # the unloaded bare arm curls its sections past 180 deg, where a few of Newton's
    # solves end above tolerance (docs/arm_statics.md): under 3 % of the 27 x 12 steps
    assert all(space.unconverged < 0.03 * 27 * 12 for space in spaces)
    assert np.all(table["area_ossicles_cm2"] > 100.0)
    assert np.all(table["area_none_cm2"] > 0.0)
    assert np.all(table["ratio"] >= 1.0)
    ws = spaces[0]
    assert len(ws.traces) == 27
    assert ws.region.area == pytest.approx(ws.area)
    assert ws.region.covers(shapely.MultiPoint(ws.planar).convex_hull.centroid)


def test_workspace_rejects_bad_input(arm):
    with pytest.raises(InputError, match="payload=-0.1"):
        workspace(arm, -0.1)
    with pytest.raises(InputError, match="p_max=1000000"):
        workspace(arm, 0.0, p_max=1e6)
    with pytest.raises(InputError, match="ossicles"):
        with_ossicles(default_arm(1), "yes")


def test_arm_report_writes_figures_and_tables(tmp_path):
    from pamarm.arm.report import arm_report
    paths = arm_report(tmp_path, n_steps=2)
    assert {p.name for p in paths} >= {"arm_pose.png", "pressure_angle.png", "workspace.png",
                                       "workspace_area_ratio.png", "workspace_area_ratio.csv",
                                       "seed_comparison.csv"}
    for path in paths:
        head = path.read_bytes()[:8]
        first_column = b"chapter" if path.name == "seed_comparison.csv" else b"load_g"
        assert head == b"\x89PNG\r\n\x1a\n" if path.suffix == ".png" else head.startswith(first_column)


def test_three_section_test_pressurizes_distal_first():
    from pamarm.arm.experiments import three_section_tests
    table = three_section_tests(loads=[0.11], tests=[(0, 1, 2)], n_steps=2)
    assert list(table["ramped_section"]) == [3, 3, 2, 2, 1, 1]
    assert table["stable"].all() and table["converged"].all()
    distal_only = table[table["ramped_section"] == 3]
    assert (distal_only["theta_deg_3"] > 40.0).all()
    # the sections above bend only under the distal section's moment (their idle PAMs slack)
    assert (distal_only[["theta_deg_1", "theta_deg_2"]].max(axis=1)
            < 0.25 * distal_only["theta_deg_3"]).all()
    last = table.iloc[-1]
    assert min(last["theta_deg_1"], last["theta_deg_2"], last["theta_deg_3"]) > 40.0
    # each section bends towards its active PAM: 0 deg, 180 deg, 240 deg (= -120)
    assert [last["phi_deg_1"], abs(last["phi_deg_2"]), last["phi_deg_3"]] == pytest.approx(
        [0.0, 180.0, -120.0], abs=3.0)
