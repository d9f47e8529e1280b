"""The "auto" orbit direction weighs the design wind, and `mission check` refuses when neither
direction can be held (mission.plan.wind_feasibility, mission.check.wind)."""

import math

import pytest

from mission.check.wind import wind_checks
from mission.plan import build_plan
from mission.plan.wind_feasibility import wind_side
from mission.scenario.loader import scenario_from_toml
from vehicles.limits import G_MPS2


def _scenario(mode: str, design: float, banks: dict[int, tuple[float, float]]) -> str:
    """A leader 1 km out (both CC arcs fit in still air) and two followers, in a wind."""
    text = f"""
schema = 1
name = "wind-direction"
[world]
target = [0.0, 0.0]
origin = {{ lat = 47.397742, lon = 8.545594, alt = 488.0 }}
[guidance]
c1 = 0.05
c2 = 0.2
graph = "nearest-connected"
wind_mode = "{mode}"
[sim]
duration = 300.0
dt = 0.05
[defaults]
bank_limits_deg = [30.0, 30.0]
airspeed_range = [12.0, 45.0]
[wind]
speed = {min(4.0, design)}
from_deg = 90.0
design_speed = {design}
[[vehicle]]
id = 1
role = "leader"
position = [1000.0, 0.0]
course_deg = 0.0
speed = 25.0
orbit_radius = 400.0
orbit_direction = "auto"
"""
    for vid, (x, y) in ((2, (1100.0, 150.0)), (3, (900.0, -150.0))):
        left, right = banks.get(vid, (30.0, 30.0))
        text += f"""
[[vehicle]]
id = {vid}
role = "follower"
position = [{x}, {y}]
course_deg = 0.0
speed = 22.0
bank_limits_deg = [{left}, {right}]
"""
    return text


def _plan(mode="air", design=8.0, banks=None):
    return build_plan(scenario_from_toml(_scenario(mode, design, banks or {}), source="test.toml"))


def test_in_still_air_both_directions_hold_and_auto_keeps_its_choice():
    assert _plan(design=0.0).vehicle(1).orbit_direction in (1, -1)


def test_air_mode_r_min_on_the_side():
    # 22 m/s at omega 25/400: radius 352 m; left bank 12 deg: (22 + 8)^2 / (g tan 12) = 432 m
    sc = scenario_from_toml(_scenario("air", 8.0, {2: (12.0, 35.0)}), source="t")
    left = wind_side(sc.vehicle(2), 1, 25.0 / 400.0, 8.0, "air")
    right = wind_side(sc.vehicle(2), -1, 25.0 / 400.0, 8.0, "air")
    assert not left.ok and right.ok
    assert left.data["r_min"] == pytest.approx(30.0**2 / (G_MPS2 * math.tan(math.radians(12.0))))
    assert "432 m on its left side" in left.why


@pytest.mark.parametrize("damaged, expect", [((12.0, 35.0), -1), ((35.0, 12.0), 1)])
def test_auto_picks_the_direction_the_damaged_follower_can_hold_in_the_design_wind(damaged, expect):
    plan = _plan(banks={2: damaged})
    assert plan.vehicle(1).orbit_direction == expect
    assert {f.status for f in wind_checks(plan) if f.check == "wind" and f.vehicle is not None} == {"ok"}


def test_ground_mode_never_flips_on_wind_alone():
    # the ground-speed hold's airspeed needs do not depend on the side
    assert (
        _plan("ground", 8.0, {2: (12.0, 35.0)}).vehicle(1).orbit_direction
        == _plan("ground", 0.0).vehicle(1).orbit_direction
    )


def test_neither_direction_is_refused_naming_vehicles_sides_wind_and_radius():
    plan = _plan(banks={2: (12.0, 35.0), 3: (35.0, 12.0)})
    refusals = [f for f in wind_checks(plan) if f.status == "fail" and f.vehicle == 1]
    assert len(refusals) == 1
    msg = refusals[0].message
    assert "neither direction" in msg and "8 m/s design wind" in msg and "air mode" in msg
    assert "vehicle 2 needs a radius of at least 432 m on its left side" in msg
    assert "vehicle 3 needs a radius of at least 432 m on its right side" in msg
