"""`mission check`'s [safety] checks: fence (orbits, CC paths, altitudes) and vertical separation."""

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mission.check import certify
from mission.check.fence import cc_arc_max_distance, safety_checks
from mission.cli.swarm import builtin_scenario_path
from mission.guidance.cc_path import cc_path
from mission.plan import build_plan
from mission.scenario import load_scenario, scenario_from_toml
from tests.conftest import CONFIG, ROOT

FENCED = (CONFIG / "fenced.toml").read_text()


def with_gains(text):
    """Gains given, so the plan skips the (slow) certified-gain search: fences do not depend on them."""
    if "c1 =" in text:
        return text
    return text.replace("[guidance]", "[guidance]\nc1 = 0.035\nc2 = 0.15", 1)


def findings(text):
    return safety_checks(build_plan(scenario_from_toml(with_gains(text), source="t.toml")))


def failed(text):
    return [f for f in findings(text) if f.status == "fail"]


def sampled_arc_max(x, y, gamma, radius, direction, n=20001):
    """Brute force: walk the CC path's first arc and take the farthest sample from the origin."""
    g = cc_path(x, y, gamma, 0.0, 0.0, radius, direction)
    kappa, sweep = float(g["curvature"]), float(g["arc_angle"])
    cx, cy, rho = float(g["centre_x"]), float(g["centre_y"]), 1.0 / abs(kappa)
    a0 = math.atan2(y - cy, x - cx)
    t = np.linspace(0.0, sweep, n)
    a = a0 + math.copysign(1.0, kappa) * t
    return float(np.max(np.hypot(cx + rho * np.cos(a), cy + rho * np.sin(a))))


@given(
    r0=st.floats(50.0, 3000.0),
    bearing=st.floats(-math.pi, math.pi),
    gamma=st.floats(-math.pi, math.pi),
    radius=st.floats(30.0, 800.0),
    direction=st.sampled_from([1, -1]),
)
def test_arc_maximum_matches_walking_the_arc(r0, bearing, gamma, radius, direction):
    x, y = r0 * math.cos(bearing), r0 * math.sin(bearing)
    g = cc_path(x, y, gamma, 0.0, 0.0, radius, direction)
    if abs(float(g["curvature"])) < 1e-9 or abs(r0 - radius) < 1.0:
        return  # straight first leg, or on the orbit already: its ends bound it
    exact = cc_arc_max_distance(x, y, gamma, 0.0, 0.0, radius, direction)
    walked = sampled_arc_max(x, y, gamma, radius, direction)
    rho = 1.0 / abs(float(g["curvature"]))
    assert exact >= walked - 1e-6 * max(1.0, exact)
    # The walk misses the peak by at most the sagitta of one step.
    assert exact - walked <= rho * (1 - math.cos(float(g["arc_angle"]) / 20000)) + 1e-6 * max(1.0, exact)


def test_shipped_safety_scenarios_pass():
    for path in [builtin_scenario_path(), CONFIG / "fenced.toml", *CONFIG.glob("jsbsim_*.toml")]:
        fs = findings(path.read_text())
        assert fs and not [f for f in fs if f.status == "fail"], (path, [f.line() for f in fs if f.status == "fail"])
        assert any(f.check == "fence" and f.status == "ok" for f in fs), path


def test_no_safety_table_says_so():
    text = (CONFIG / "realistic.toml").read_text()
    (only,) = findings(text)
    assert only.status == "info" and "not checked" in only.message


def test_an_orbit_outside_the_fence_fails_naming_the_vehicle():
    # Aircraft 5 starts inside (316 m) but settles at 432 m; 2..4 start outside 430 m; the leader
    # (start 427 m, orbit 300 m) is inside.
    text = FENCED.replace("fence_radius = 2500.0", "fence_radius = 430.0")
    text = text.replace("position = [100.0, 800.0]", "position = [100.0, 300.0]")
    bad = {f.vehicle: f for f in failed(text)}
    assert set(bad) == {2, 3, 4, 5}
    assert "its orbit reaches 432 m from the origin, outside fence_radius 430 m" in bad[5].message
    assert "its start" in bad[3].message


def test_an_orbit_about_an_offset_target_counts_from_the_origin():
    text = FENCED.replace("target = [0.0, 0.0]", "target = [2300.0, 0.0]")
    bad = failed(text)
    assert {f.vehicle for f in bad} >= {1, 2, 3, 4, 5}
    assert all("orbit" in f.message or "CC path" in f.message for f in bad)


def test_a_cc_path_that_swings_out_fails_even_if_start_and_orbit_are_inside():
    # A leader 400 m north heading north-west onto a CCW orbit of 300 m: the CC path's first arc
    # is a wide left turn that swings ~4.4 km out before it meets the orbit.
    text = FENCED.replace('orbit_direction = "auto"', 'orbit_direction = "ccw"')
    text = text.replace("position = [-400.0, 150.0]\ncourse_deg = 180.0", "position = [0.0, 400.0]\ncourse_deg = 315.0")
    leader = scenario_from_toml(text, source="t.toml").vehicle(1)
    arc = cc_arc_max_distance(*leader.position_m, leader.gamma_rad, 0.0, 0.0, 300.0, 1)
    assert arc > 2500.0
    bad = [f for f in failed(text) if f.vehicle == 1]
    assert len(bad) == 1 and f"its CC path reaches {arc:.0f} m" in bad[0].message
    # A fence wide enough for the arc passes it.
    assert not [f for f in failed(text.replace("fence_radius = 2500.0", "fence_radius = 5000.0")) if f.vehicle == 1]


def test_altitudes_outside_the_band_fail():
    bad = failed(FENCED.replace("fence_alt_min = 40.0", "fence_alt_min = 100.0"))
    assert [f.vehicle for f in bad] == [1] and "at or below fence_alt_min" in bad[0].message
    bad = failed(FENCED.replace("fence_alt_max = 300.0", "fence_alt_max = 150.0"))
    assert [f.vehicle for f in bad] == [5] and "at or above fence_alt_max" in bad[0].message


def test_shared_radius_band_without_vertical_separation_names_the_pair():
    bad = failed(FENCED.replace("altitude = 145.0", "altitude = 125.0"))
    assert len(bad) == 1 and bad[0].check == "separation"
    assert bad[0].data["pair"] == [2, 4] and "aircraft 2" in bad[0].message and "and 4" in bad[0].message
    # A wider band catches more pairs: 5's 432 m orbit is within 80 m of 2's and 4's 360 m.
    wide = failed(FENCED.replace("min_vertical_separation = 20.0", "min_vertical_separation = 80.0"))
    assert {tuple(f.data["pair"]) for f in wide} >= {(2, 4)}


@pytest.mark.integration
def test_mission_check_exits_1_and_names_the_pair(tmp_path):
    path = tmp_path / "close.toml"
    path.write_text(FENCED.replace("altitude = 145.0", "altitude = 125.0"))
    run = subprocess.run(
        [sys.executable, "-m", "mission.cli", "check", str(path)], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 1
    assert "FAIL separation: aircraft 2" in run.stdout and "FAILED" in run.stdout
    assert load_scenario(CONFIG / "fenced.toml").safety.min_vertical_separation == 20.0


def test_safety_findings_are_part_of_mission_check():
    plan = build_plan(scenario_from_toml(with_gains(FENCED), source="t.toml"))
    kinds = {f.check for f in certify(plan)}
    assert {"fence", "separation", "stability"} <= kinds
