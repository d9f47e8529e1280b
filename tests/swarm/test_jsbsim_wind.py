"""A JSBSim swarm in wind (config/jsbsim_wind.toml: three c172x, 9.5 m/s from 250°, w/V 0.22-0.24,
light MIL-F-8785C turbulence fed to JSBSim as gusts), through the full stack: router, vehicle
processes, agents, real zenoh and MAVLink; readiness from the processes themselves. Every agent
flies the ground-frame law and holds its ground speed by GUIDED_CHANGE_SPEED (docs/guides/wind.md).

Judged over the last two laps as the summary judges convergence in wind: each aircraft encircles
the target and its lap-mean ground distance is within the light-turbulence band (5%) of its
expected radius. The inner loops hold each aircraft's altitude within 12 m of its layer."""

import math

import pytest

from mission.agent.flightlog import latest_log, read_flight_log
from mission.plan import build_plan
from mission.scenario import load_scenario
from mission.swarm.run import Swarm, SwarmOptions
from tests.conftest import CONFIG

pytest.importorskip("jsbsim")
pytestmark = [pytest.mark.integration, pytest.mark.slow]

K = 4.0  # 94-95% of the agents' deadlines met at load 15 on 2 cores
DURATION_S = 300.0  # the batch simulator settles this scenario in ~110 s
LAP_S = 2 * math.pi * 615.0 / 41.0  # the leader's ground circle: 94 s
WINDOW_S = 2 * LAP_S
LIGHT_BAND = 0.05  # docs/guides/wind.md: the lap-mean band in light turbulence
# Altitude: the worst dip measured was 9.9 m (aircraft 2; the backend alone holds < 10 m in light
# turbulence, tests/sim_bridge/test_jsbsim_turbulence.py), in JSBSim's milspec "light", whose
# vertical gusts are ~2.6x the Dryden figure (docs/guides/jsbsim.md#wind-and-turbulence). 12 m
# leaves that a margin and still fails a loop that loses its height (the PX4 agent's own hold,
# flown on the backend in this turbulence, sinks ~21 m: docs/guides/jsbsim.md#px4-on-jsbsim).
ALT_TOL_M = 12.0


def winding(rows) -> float:
    """Turns about the target (+ counter-clockwise) along the logged ground track."""
    angles = [math.atan2(r["y"], r["x"]) for r in rows]
    return sum(math.remainder(b - a, math.tau) for a, b in zip(angles, angles[1:])) / math.tau


def test_jsbsim_swarm_in_wind_encircles_within_the_band(tmp_path):
    path = CONFIG / "jsbsim_wind.toml"
    plan = build_plan(load_scenario(path))
    assert plan.scenario.wind is not None and plan.scenario.wind.turbulence == "light"
    opts = SwarmOptions(scenario_path=path, backend="jsbsim", time_scale=K, duration_s=DURATION_S, log_dir=tmp_path)
    with Swarm(plan, opts) as swarm:
        swarm.run_for(DURATION_S)
    for vp in plan.vehicles:
        spec = plan.scenario.vehicle(vp.id)
        _, rows, _ = read_flight_log(latest_log(tmp_path, vp.id))
        assert rows[-1]["t"] >= DURATION_S - 5.0, (vp.id, rows[-1]["t"])
        window = [r for r in rows if r["t"] >= rows[-1]["t"] - WINDOW_S]
        ratio = [math.hypot(r["x"], r["y"]) / vp.radius_expected for r in window]
        mean = sum(ratio) / len(ratio)
        info = (vp.id, round(min(ratio), 3), round(mean, 4), round(max(ratio), 3))
        assert winding(window) >= 0.9 * WINDOW_S / LAP_S, info  # counter-clockwise, about once a lap
        assert abs(mean - 1.0) <= LIGHT_BAND, info
        assert max(abs(r["z"] - spec.altitude_m) for r in rows) < ALT_TOL_M, (vp.id, min(r["z"] for r in rows))
        # the hold at work: airspeed swings about speed -+ w
        airspeed = [r["speed"] for r in window]
        assert max(airspeed) - min(airspeed) > 1.5 * plan.scenario.wind.speed_mps, (vp.id, min(airspeed), max(airspeed))
