"""A mock swarm over MAVLink in wind (config/wind.toml: 6.5 m/s, w/V 0.18-0.30, light turbulence):
every agent flies the ground-frame law, holds its ground speed by airspeed setpoints, and keeps
its orbit. Real processes, real zenoh, real MAVLink; readiness from the processes themselves."""

import math

import pytest

from mission.agent.course_hold import MAX_COURSE_ERROR_RAD
from mission.agent.flightlog import latest_log, read_flight_log
from mission.plan import build_plan
from mission.report import summarise
from mission.scenario import load_scenario
from mission.swarm.run import Swarm, SwarmOptions
from tests.conftest import CONFIG

pytestmark = [pytest.mark.integration, pytest.mark.slow]
DURATION_S = 450.0
WINDOW_S = 150.0  # the last two laps of the 300 m leader orbit at 25 m/s


def test_mock_swarm_in_wind_holds_its_orbits_with_the_ground_frame_law(tmp_path):
    path = CONFIG / "wind.toml"
    plan = build_plan(load_scenario(path))
    opts = SwarmOptions(scenario_path=path, time_scale=5.0, duration_s=DURATION_S, log_dir=tmp_path)
    with Swarm(plan, opts) as swarm:
        flown = swarm.run_for(DURATION_S)
        name = swarm.swarm_name
    for vp in plan.vehicles:
        spec = plan.scenario.vehicle(vp.id)
        _, rows, _ = read_flight_log(latest_log(tmp_path, vp.id))
        window = [r for r in rows if r["t"] >= rows[-1]["t"] - WINDOW_S]
        ratio = [math.hypot(r["x"], r["y"]) / vp.radius_expected for r in window]
        airspeed = [r["speed"] for r in window]
        # Light turbulence: the 10% band (the batch simulator keeps this scenario within ~5%).
        assert 0.9 < min(ratio) and max(ratio) < 1.1, (vp.id, min(ratio), max(ratio))
        # The hold is at work: the airspeed swings with the wind, about v -+ w, within its range.
        lo, hi = spec.airspeed_bounds
        assert max(airspeed) - min(airspeed) > 8.0, (vp.id, min(airspeed), max(airspeed))
        assert lo - 0.5 <= min(airspeed) and max(airspeed) <= hi + 0.5
        # The course hold's error, logged per tick ("ce"): the light gusts' swings of the course
        # (a few hundredths of a radian), within the hold's clamp.
        ce = [r["ce"] for r in window]
        assert all(isinstance(e, float) and abs(e) <= MAX_COURSE_ERROR_RAD for e in ce), vp.id
        assert 0.005 < max(abs(e) for e in ce), (vp.id, max(abs(e) for e in ce))
    # The summary `mission swarm` prints, from the same logs: judged by the wind rule (light
    # turbulence: the 5% band on lap means), with the batch simulator's wind keys.
    summary = summarise(plan, [tmp_path], name, "swarm-mock", flown).summary
    assert summary["wind"] == {**summary["wind"], "speed": 6.5, "from_deg": 250.0, "band": 0.05}
    for row in summary["vehicles"]:
        r = row["radius_expected"]
        assert row["encircles"], row
        assert row["converged"] and row["t_converged"] is not None, row
        assert 0.9 * r < row["ground_distance_min"] < r < row["ground_distance_max"] < 1.1 * r, row
        assert row["lap_distance_error_max"] <= 0.05 and row["ground_distance_rms_error"] < 0.05, row
        assert row["airspeed_max"] - row["airspeed_min"] > 8.0, row  # the hold swings the airspeed
        assert 0.0 < row["bank_peak_deg"] <= 35.0 + 1e-6, row  # within the strongest side's limit
        # The autopilot's own estimate (WIND, streamed by default), read back from the agent's tlog:
        # the wind the vehicle flies in, averaged over the window's gusts.
        est = row["wind_estimated"]
        assert est["speed"] == pytest.approx(6.5, abs=1.0) and est["samples"] >= 100, row
        assert abs((est["from_deg"] - 250.0 + 180.0) % 360.0 - 180.0) < 10.0, row
    assert summary["converged"] is True
