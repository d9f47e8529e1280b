"""The course hold in the batch engines: a gust's swing of the course is flown out, so a leader
in moderate turbulence keeps its ground orbit (docs/guides/wind.md, "Gusts and the course hold")."""

import numpy as np
import pytest

from mission.plan import build_plan
from mission.scenario import scenario_from_dict
from mission.sim.numba_engine import integrate_numba
from mission.sim.problem import problem_from_plans
from mission.sim.summary import wind_statistics


def _leader(from_deg, seed, turbulence="moderate"):
    raw = {
        "schema": 1,
        "world": {"target": [0.0, 0.0], "origin": {"lat": 47.0, "lon": 8.0}},
        "defaults": {"bank_limits_deg": [30.0, 30.0]},
        "wind": {"speed": 7.5, "from_deg": from_deg, "turbulence": turbulence, "seed": seed},
        "vehicle": [{"id": 1, "role": "leader", "position": [300.0, 0.0], "gamma": float(np.pi / 2), "speed": 25.0,
                     "orbit_radius": 300.0, "orbit_direction": "ccw", "airspeed_range": [15.0, 35.0]}],
    }  # fmt: skip
    return build_plan(scenario_from_dict(raw, source="<leader in gusts>"))


@pytest.fixture(scope="module")
def flown():
    """12 leaders in moderate turbulence and one in a steady wind, in one batch (one kernel run)."""
    plans = [_leader(d, seed) for seed in (1, 2, 3) for d in (0.0, 90.0, 180.0, 270.0)]
    plans.append(_leader(45.0, 1, "none"))
    res = integrate_numba(problem_from_plans(plans), 600.0, 0.05)
    return [wind_statistics(res, i) for i in range(len(plans))]


def _band(st):
    return max(abs(st["d_min"] / 300.0 - 1.0), abs(st["d_max"] / 300.0 - 1.0))


def test_a_leader_in_moderate_turbulence_keeps_its_ground_orbit(flown):
    # Without the course hold this leader strayed up to 10.8 % off its 300 m orbit (w/V = 0.3,
    # 20 seeds x 8 directions, issue 21's scenes); with it, ~4 %. 12 runs here, judged at 7 %.
    assert all(st["winding"] >= 0.9 * st["laps"] for st in flown[:-1])
    assert 0.0 < max(_band(st) for st in flown[:-1]) <= 0.07


def test_a_steady_wind_leaves_the_course_hold_idle(flown):
    # No gusts, no course error: the law is exactly the one without the hold, and the leader's
    # ground orbit is exact (the 1 % band of a steady wind; here far inside it).
    assert _band(flown[-1]) < 1e-3
