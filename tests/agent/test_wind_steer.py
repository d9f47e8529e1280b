"""The agent under the ground-frame law: bank from ground speed and crab, an airspeed setpoint."""

import math

import pytest

from mission.agent.core import AgentCore, OwnState, params_from_plan
from mission.agent.wind_steer import SETPOINT_LEAD_S, steer_in_wind, wind_steer_params
from mission.guidance.wind import AIRSPEED_RATE_MAX
from mission.plan import build_plan
from mission.scenario import load_scenario
from tests.conftest import CONFIG
from vehicles.limits import G_MPS2


def _leader_on_orbit(plan, crab):
    """Leader 1 of the scenario on its orbit at the ground speed it holds, crabbing by ``crab``."""
    spec = plan.scenario.vehicle(1)
    r = plan.vehicle(1).orbit_radius
    course = math.pi / 2  # at (r, 0) flying CCW
    return OwnState(0.0, r, 0.0, course, spec.speed_mps * 1.1, 0.0, spec.speed_mps, course + crab)


def test_ground_mode_banks_from_ground_speed_and_crab_and_sets_airspeed():
    plan = build_plan(load_scenario(CONFIG / "wind.toml"))
    core = AgentCore(params_from_plan(plan, 1))
    assert core.p.wind is not None and core.p.wind.ground_speed_mps == 25.0
    own = _leader_on_orbit(plan, 0.2)
    cmd = core.step(own, {})
    u = cmd.u_cmd
    # On the orbit, at its ground speed: the feed-forward lateral acceleration v u cos(crab).
    rate = own.ground_speed_mps * u * math.sin(0.2)
    lat = (own.ground_speed_mps * u - rate * math.sin(0.2)) / math.cos(0.2)
    assert cmd.bank_rad == pytest.approx(-math.atan(lat / G_MPS2), rel=1e-9)
    assert abs(cmd.bank_rad) < abs(math.atan(own.ground_speed_mps * u / G_MPS2))  # never more than still air
    assert cmd.airspeed_mps == pytest.approx(own.speed_mps + SETPOINT_LEAD_S * rate, rel=1e-9)


def test_still_air_scenario_keeps_todays_law():
    plan = build_plan(load_scenario(CONFIG / "realistic.toml"))
    core = AgentCore(params_from_plan(plan, 1))
    assert core.p.wind is None
    own = _leader_on_orbit(plan, 0.2)
    cmd = core.step(own, {})
    assert cmd.airspeed_mps is None
    assert cmd.bank_rad == pytest.approx(-math.atan(cmd.u_cmd * own.speed_mps / G_MPS2), rel=1e-12)


def test_airspeed_setpoint_stays_in_range_and_saturation_is_reported():
    sc = load_scenario(CONFIG / "wind.toml")
    p = wind_steer_params(sc, sc.vehicle(3))
    lo, hi = p.airspeed_min_mps, p.airspeed_max_mps
    w = steer_in_wind(p, 0.2, 10.0, hi, 1.0, 0.5)  # far too slow over ground, already at max airspeed
    assert w.airspeed_mps == hi and w.saturated
    w = steer_in_wind(p, 0.0, 40.0, lo, 0.5, 0.5)
    assert w.airspeed_mps == lo and w.saturated
    assert AIRSPEED_RATE_MAX <= 1.5  # what the mock's (and a small airframe's) airspeed slew follows


def test_on_its_airspeed_bound_the_agent_keeps_the_path_as_the_engines_do():
    # 3 m/s short over ground with the airspeed on its maximum: the agent flies the law's u as
    # u V_g / v (mission.guidance.wind.path_rate), the path's curvature u / v, as the engines'
    # wind_step does; with 5 m/s of headroom it flies u itself (the hold restores V_g).
    from mission.guidance.demand import wind_step
    from mission.guidance.wind import MODE_GROUND

    sc = load_scenario(CONFIG / "wind.toml")
    p = wind_steer_params(sc, sc.vehicle(3))
    v, u, vg, course = p.ground_speed_mps, 0.05, p.ground_speed_mps - 3.0, 0.5
    hi = p.airspeed_max_mps
    wx, wy = vg * math.cos(course) - hi, vg * math.sin(course)  # leaves the air velocity (hi, 0)
    heading = 0.0  # the air velocity points along +x
    pinned = steer_in_wind(p, u, vg, hi, heading, course)
    assert pinned.course_rate_radps == pytest.approx(u * vg / v, rel=1e-9)
    lo, lat_lo, lat_hi = p.airspeed_min_mps, p.lat_min_mps2, p.lat_max_mps2
    rates = wind_step(MODE_GROUND, v, vg, u, 0.0, math.cos(course), math.sin(course), wx, wy, lo, hi, lat_lo, lat_hi)
    assert rates[2] == pytest.approx(hi, rel=1e-12) and rates[0] == pytest.approx(pinned.course_rate_radps, rel=1e-9)
    free = steer_in_wind(p, u, vg, hi - 5.0, heading, course)
    assert free.course_rate_radps == pytest.approx(u, rel=1e-9)
