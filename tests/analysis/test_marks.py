"""What the figures mark, without drawing: damaged aircraft, convergence times, label spreading."""

import math
from pathlib import Path

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from mission.analysis.marks import converged_times, damaged_ids, orbit_label_angles, spread
from mission.plan import build_plan
from mission.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
BUILTIN = ROOT / "mission" / "scenario" / "builtin.toml"


def test_the_builtin_damaged_aileron_is_the_one_damaged_aircraft():
    assert damaged_ids(load_scenario(BUILTIN).vehicles) == {3}
    assert damaged_ids(load_scenario(ROOT / "config" / "jsbsim_mixed.toml").vehicles) == {3}


def test_a_fleet_built_asymmetric_on_purpose_has_no_damaged_aircraft():
    # the paper's Case 1: every vehicle [-8, +4] rad/s, at different speeds
    assert damaged_ids(load_scenario(ROOT / "config" / "case1.toml").vehicles) == set()
    assert damaged_ids(load_scenario(ROOT / "config" / "case2.toml").vehicles) == set()


def test_convergence_times_count_from_each_aircrafts_first_logged_sample():
    plan = build_plan(load_scenario(BUILTIN))
    t = np.arange(0.0, 100.0, 1.0)
    x = np.ones((t.size, 5))
    x[:20, 1] = np.nan  # aircraft 2's log starts 20 s late
    summary = {
        "vehicles": [
            {"id": 1, "converged": True, "t_converged": 30.0},
            {"id": 2, "converged": True, "t_converged": 30.0},
            {"id": 3, "converged": False, "t_converged": None},
            {"id": 5, "converged": True, "t_converged": 5.0},
        ]
    }
    assert converged_times(plan, t, x, summary) == [30.0, 50.0, None, None, 5.0]
    assert converged_times(plan, t, x, None) == [None] * 5


@given(
    st.lists(st.floats(-10, 10, allow_nan=False), min_size=1, max_size=12),
    st.floats(0.01, 1.0),
)
def test_spread_labels_keep_their_order_and_a_gap(positions, gap):
    placed = spread(positions, gap)
    order = np.argsort(positions, kind="stable")
    assert np.all(np.diff(placed[order]) >= gap - 1e-9)
    # a label moves no farther than the whole pile it belongs to could need
    assert np.max(np.abs(placed - np.asarray(positions))) <= gap * len(positions) + 1e-9


def test_spread_leaves_labels_alone_when_they_already_fit():
    assert np.allclose(spread([0.1, 0.5, 0.9], 0.1, 0.0, 1.0), [0.1, 0.5, 0.9])


def test_spread_stays_inside_its_bounds_when_there_is_room():
    placed = spread([0.99, 0.995, 1.0], 0.1, 0.0, 1.0)
    assert placed.max() <= 1.0 + 1e-9 and placed.min() >= 0.0


def test_orbit_labels_of_concentric_orbits_do_not_stack():
    radii = [300.0, 310.0, 320.0, None]
    w, h = 120.0, 40.0
    angles = orbit_label_angles((0.0, 0.0), radii, avoid=[(0.0, 0.0), (300.0, 0.0)], label_size=(w, h))
    assert angles[3] is None
    pts = [(r * math.cos(a), r * math.sin(a)) for r, a in zip(radii[:3], angles[:3])]
    for i in range(3):
        assert abs(pts[i][0] - 300.0) > w / 2 or abs(pts[i][1]) > h / 2  # the marker at (300, 0) stays visible
        for j in range(i):  # label boxes apart
            assert abs(pts[i][0] - pts[j][0]) >= w or abs(pts[i][1] - pts[j][1]) >= h
