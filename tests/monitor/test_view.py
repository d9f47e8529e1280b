"""The monitor's pure side: circles of curvature, expectations, rows and alerts."""

import math

import msgspec
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mission.monitor.colours import OKABE_ITO
from mission.monitor.geometry import MIN_TURN_RATE_RADPS, curvature_circle, estimate_target
from mission.monitor.view import Fence, Observed, ScenarioFacts, alerts_of, build_view, facts_from_plan, mode_of
from mission.plan import build_plan
from mission.scenario import load_scenario
from tests.bus.helpers import follower, leader
from tests.conftest import CONFIG

finite = st.floats(-1e4, 1e4, allow_nan=False)


def on_circle(centre, radius, theta, direction, speed):
    """State of an aircraft flying a circle: position, heading tangent in the flying direction, rate."""
    x = centre[0] + radius * math.cos(theta)
    y = centre[1] + radius * math.sin(theta)
    gamma = theta + direction * math.pi / 2
    return (x, y), gamma, speed, direction * speed / radius


@given(finite, finite, st.floats(5.0, 3000.0), st.floats(-10.0, 10.0), st.sampled_from([1, -1]), st.floats(5.0, 60.0))
def test_curvature_centre_of_a_circling_aircraft_is_the_circle_centre(cx, cy, radius, theta, direction, speed):
    xy, gamma, v, u = on_circle((cx, cy), radius, theta, direction, speed)
    centre, r = curvature_circle(xy, gamma, v, u)
    if abs(u) < MIN_TURN_RATE_RADPS:  # kilometres wide at a crawl: treated as straight flight
        assert np.isnan(r) and np.all(np.isnan(centre))
        return
    assert np.allclose(centre, (cx, cy), atol=1e-6 * max(1.0, radius, abs(cx), abs(cy)))
    assert r == pytest.approx(radius, rel=1e-9)


def test_curvature_batch_equals_one_by_one():
    rng = np.random.default_rng(3)
    xy, gamma = rng.normal(size=(7, 2)) * 100, rng.uniform(-4, 4, 7)
    v, u = rng.uniform(10, 40, 7), rng.uniform(-0.5, 0.5, 7)
    u[2] = 0.0  # straight: no circle
    centres, radii = curvature_circle(xy, gamma, v, u)
    for k in range(7):
        c, r = curvature_circle(xy[k], gamma[k], v[k], u[k])
        np.testing.assert_array_equal(c, centres[k])
        np.testing.assert_array_equal(r, radii[k])
    assert np.isnan(radii[2]) and np.all(np.isnan(centres[2]))
    assert estimate_target(centres[[2]]) is None


def _msg(base, xy, gamma, speed, rate, **changes):
    return msgspec.structs.replace(
        base, x_m=xy[0], y_m=xy[1], gamma_rad=gamma, speed_mps=speed, turn_rate_radps=rate, **changes
    )


def _swarm_on_orbits(target=(40.0, -25.0)):
    """Leader 1 on a 100 m CCW orbit at 20 m/s (0.2 rad/s); follower 2 (30 m/s) at 120 m behind it."""
    xy, g, v, u = on_circle(target, 100.0, 0.3, 1, 20.0)
    one = _msg(leader(1), xy, g, v, u)
    xy, g, v, u = on_circle(target, 120.0, 1.1, 1, 30.0)
    two = _msg(follower(2, out=1, root=1), xy, g, v, 0.21)
    return {1: Observed(one, 0.05, True), 2: Observed(two, 0.05, True)}


FACTS = ScenarioFacts(
    name="t",
    target_m=(40.0, -25.0),
    origin_alt_m=488.0,
    roles={1: "leader", 2: "follower", 3: "follower"},
    speed_mps={1: 20.0, 2: 30.0, 3: 25.0},
    orbits={1: (100.0, 1)},
)


def test_rows_against_the_scenario():
    view = build_view(_swarm_on_orbits(), FACTS, 1.5)
    rows = {r["id"]: r for r in view["aircraft"]}
    assert view["target"] == {"x": 40.0, "y": -25.0, "source": "scenario"}
    assert view["orbits"] == [{"leader": 1, "x": 40.0, "y": -25.0, "r": 100.0, "direction": 1, "colour": OKABE_ITO[0]}]
    assert rows[1]["radius_expected"] == 100.0 and rows[1]["radius_error"] == pytest.approx(0.0, abs=1e-9)
    assert rows[1]["turn_rate_expected"] == pytest.approx(0.2)
    # follower: v_i/|omega_root| = 30/0.2 = 150 m, and it is at 120 m
    assert rows[2]["radius_expected"] == pytest.approx(150.0)
    assert rows[2]["radius_error"] == pytest.approx(-30.0)
    assert rows[2]["turn_rate_expected"] == pytest.approx(0.2)
    assert [r["alerts"] for r in view["aircraft"]] == [[], []]
    assert view["not_heard"] == [{"id": 3, "role": "follower"}]


def test_rows_from_the_messages_alone():
    view = build_view(_swarm_on_orbits(), None, 1.5)
    rows = {r["id"]: r for r in view["aircraft"]}
    assert view["target"]["source"] == "estimated"
    assert (view["target"]["x"], view["target"]["y"]) == pytest.approx((40.0, -25.0))
    (orbit,) = view["orbits"]
    assert orbit["leader"] == 1 and orbit["r"] == pytest.approx(100.0) and orbit["direction"] == 1
    assert rows[1]["radius_expected"] is None  # nothing to compare a leader with but itself
    assert rows[2]["radius_expected"] == pytest.approx(150.0)  # its own speed over the leader's rate
    assert rows[2]["turn_rate_expected"] == pytest.approx(0.2)
    assert view["not_heard"] == []


def test_a_row_is_stale_when_its_aircraft_left_or_fell_silent():
    observed = _swarm_on_orbits()
    observed[1] = Observed(observed[1].msg, 0.1, alive=False)  # liveliness token gone
    observed[2] = Observed(observed[2].msg, 2.0, alive=True)  # token there, but silent for 2 s
    rows = build_view(observed, FACTS, 1.5)["aircraft"]
    assert [(r["stale"], r["alerts"][0]["kind"]) for r in rows] == [(True, "stale"), (True, "stale")]
    fresh = build_view(_swarm_on_orbits(), FACTS, 1.5)["aircraft"]
    assert not any(r["stale"] for r in fresh)


def kinds(alerts) -> list[str]:
    return [a.kind for a in alerts]


def test_alerts_fence_no_path_failsafe_and_override():
    fenced = ScenarioFacts(**{**FACTS.__dict__, "fence": Fence(radius_m=500.0, alt_min_m=30.0, alt_max_m=400.0)})
    inside = leader(1, x_m=100.0, y_m=100.0, alt_m=588.0)  # 100 m above the origin, 141 m out
    assert kinds(alerts_of(inside, False, fenced)) == []
    assert kinds(alerts_of(msgspec.structs.replace(inside, x_m=600.0), False, fenced)) == ["fence"]
    assert kinds(alerts_of(msgspec.structs.replace(inside, alt_m=500.0), False, fenced)) == ["fence"]  # 12 m up
    lost = follower(2, out=None, hops=None, root=None)
    assert kinds(alerts_of(lost, True, fenced)) == ["stale", "no path"]
    # fields a newer sender appends to schema 1 (mode, pilot override) are read when present
    overridden = msgspec.structs.replace(inside, pilot_override=True)  # schema 1's appended field
    assert kinds(alerts_of(overridden, False, None)) == ["pilot override"]
    assert (mode_of(inside), mode_of(overridden)) == ("GUIDED", "not GUIDED")
    # a mode string, should a sender append one, names the mode and flags the failsafe ones
    newer = msgspec.structs.replace(overridden, mode="RTL")  # now a field of schema 1
    assert kinds(alerts_of(newer, False, None)) == ["failsafe", "pilot override"] and mode_of(newer) == "RTL"


def test_facts_from_the_builtin_plan():
    plan = build_plan(load_scenario(CONFIG.parent / "mission" / "scenario" / "builtin.toml"))
    facts = facts_from_plan(plan)
    assert facts.roles == {1: "leader", 2: "follower", 3: "follower", 4: "follower", 5: "follower"}
    radius, direction = facts.orbits[1]
    assert radius == 300.0 and direction in (1, -1)
    assert facts.leader_omega(1) == pytest.approx(direction * 30.0 / 300.0)
    assert facts.leader_omega(2) is None


def test_the_fence_comes_from_the_scenario_safety_table():
    scenario = load_scenario(CONFIG / "fenced.toml")
    fence = facts_from_plan(build_plan(scenario)).fence
    safety = scenario.safety
    assert fence == Fence(safety.fence_radius, safety.fence_alt_min, safety.fence_alt_max) != Fence()


def test_the_wind_comes_from_the_scenario_and_reaches_the_page_model():
    facts = facts_from_plan(build_plan(load_scenario(CONFIG / "wind.toml")))
    assert facts.wind == {"speed_mps": 6.5, "from_deg": 250.0, "turbulence": "light"}
    assert build_view({}, facts, 3.0)["wind"] == facts.wind
    still = facts_from_plan(build_plan(load_scenario(CONFIG / "case1.toml")))
    assert still.wind is None and build_view({}, still, 3.0)["wind"] is None
