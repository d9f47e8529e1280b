"""The batch simulator in wind: both engines agree, still air is still air, and the ground-frame
law holds a ground circle exactly where today's law does not."""

import numpy as np
import pytest

from mission.plan import build_plan
from mission.scenario import scenario_from_dict
from mission.sim.montecarlo import random_plans
from mission.sim.numba_engine import integrate_numba
from mission.sim.numpy_engine import integrate_numpy
from mission.sim.problem import problem_from_plans
from mission.sim.wind_scenes import with_wind


def _windy(plans, speed, turbulence="none", mode="ground"):
    return [
        build_plan(with_wind(p.scenario, speed, 45.0 * k, turbulence, seed=k + 1, mode=mode))
        for k, p in enumerate(plans)
    ]


@pytest.mark.parametrize("mode, turbulence", [("ground", "none"), ("air", "none"), ("ground", "moderate"),
                                              ("air", "severe")])  # fmt: skip
def test_numba_kernel_equals_numpy_reference_in_wind(mode, turbulence):
    plans = _windy(random_plans(3, 5, seed=7), 6.0, turbulence, mode)
    problem = problem_from_plans(plans)
    a = integrate_numba(problem, 10.0, 0.01, trace_every=50)
    b = integrate_numpy(problem, 10.0, 0.01, trace_every=50)
    for name in ("x", "y", "radius", "trace_x", "trace_y", "trace_airspeed"):
        assert np.allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-6), name
    for name in ("gamma", "turn_rate", "trace_u", "ground_speed"):
        assert np.allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-9), name
    for name in a.wind_books._fields:
        assert np.allclose(getattr(a.wind_books, name), getattr(b.wind_books, name), rtol=1e-9, atol=1e-9), name


def test_all_three_engines_agree_with_the_airspeed_on_its_bounds():
    # Ranges of 0.85..1.15 x speed cannot hold v -+ 6 m/s: the hold sits on its bounds, where the
    # law flies u V_g / v (mission.guidance.wind.path_rate) and blends over the band; the engines
    # must agree there too, not only where the hold holds.
    from mission.sim.lanes_wind import integrate_lanes_wind

    plans = [
        build_plan(with_wind(p.scenario, 6.0, 45.0 * k, "moderate", seed=k + 1, airspeed_scale=(0.85, 1.15)))
        for k, p in enumerate(random_plans(3, 5, seed=7))
    ]
    problem = problem_from_plans(plans)
    b = integrate_numpy(problem, 30.0, 0.01, trace_every=50)
    assert np.all(b.wind_books.airspeed_sat_s > 0.0)  # every vehicle was on a bound
    for a in (integrate_numba(problem, 30.0, 0.01, trace_every=50), integrate_lanes_wind(problem, 30.0, 0.01, 50)):
        for name in ("x", "y", "radius", "trace_x", "trace_y", "trace_airspeed"):
            assert np.allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-6), name
        for name in ("gamma", "turn_rate", "trace_u", "ground_speed"):
            assert np.allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-9), name


def test_a_calm_wind_table_flies_the_still_air_trajectories():
    plans = random_plans(2, 5, seed=11)
    still = integrate_numba(problem_from_plans(plans), 10.0, 0.01)
    calm = integrate_numba(problem_from_plans(_windy(plans, 0.0)), 10.0, 0.01)
    assert np.allclose(calm.x, still.x, atol=1e-6) and np.allclose(calm.y, still.y, atol=1e-6)
    assert np.allclose(calm.ground_speed, problem_from_plans(plans).speed, atol=1e-9)


def _orbit_chain(mode, ratio):
    """The chain of the wind notes: leader 20 m/s on a 200 m orbit from t = 0, followers at
    22/18/25 m/s behind each other, certified gains; wind ratio x 20 m/s from the south-west."""
    vehicles = [{"id": 1, "role": "leader", "position": [200.0, 0.0], "gamma": 1.5707963267948966, "speed": 20.0,
                 "orbit_radius": 200.0, "orbit_direction": "ccw"}]  # fmt: skip
    for vid, speed, pos in ((2, 22.0, [0.0, 240.0]), (3, 18.0, [-190.0, 0.0]), (4, 25.0, [0.0, -260.0])):
        vehicles.append({"id": vid, "role": "follower", "position": pos, "gamma": 3.14, "speed": speed,
                         "out_neighbour": vid - 1})  # fmt: skip
    raw = {
        "schema": 1,
        "world": {"target": [0.0, 0.0], "origin": {"lat": 47.0, "lon": 8.0}},
        "defaults": {"bank_limits_deg": [35.0, 35.0]},
        "vehicle": vehicles,
    }
    sc = scenario_from_dict(raw, source="<chain>")
    return build_plan(with_wind(sc, ratio * 20.0, 225.0, mode=mode, airspeed_scale=(0.6, 1.4)))


def test_ground_mode_holds_a_ground_circle_exactly_and_the_chain_settles():
    result = integrate_numba(problem_from_plans([_orbit_chain("ground", 0.3)]), 1200.0, 0.02)
    b, w = result.wind_books, result.wind_window
    # The leader never left its orbit: the ground-frame model is the paper's.
    assert b.d_min[0] == pytest.approx(200.0, rel=1e-4) and b.d_max[0] == pytest.approx(200.0, rel=1e-4)
    assert np.all(b.d_min / w.radius > 0.99) and np.all(b.d_max / w.radius < 1.01)
    laps = (result.duration_s - w.start) / w.lap
    assert np.all(b.sweep / (2 * np.pi) >= 0.9 * laps)  # every one circles the target
    # The hold saturates its airspeed rate only in the joins (seconds of the 1200), and says so.
    assert np.all(b.airspeed_sat_s < 12.0) and b.airspeed_sat_s[0] == 0.0


def test_todays_law_in_the_same_wind_is_far_off():
    result = integrate_numba(problem_from_plans([_orbit_chain("air", 0.2)]), 1200.0, 0.02)
    b, w = result.wind_books, result.wind_window
    assert b.d_max[0] - b.d_min[0] > 20.0  # the leader's orbit hold is +-15..30 m off
    assert np.max(b.d_max / w.radius) > 1.2


def test_summary_in_wind_reports_ground_distance_encircling_airspeed_and_bank():
    from mission.scenario import load_scenario
    from mission.sim.run import simulate
    from tests.conftest import CONFIG

    scenario = load_scenario(CONFIG / "wind.toml")
    ranges = {vs.id: vs.airspeed_bounds for vs in scenario.vehicles}  # aircraft 3 flies [12, 40]
    summary, _ = simulate(build_plan(scenario), 900.0, 0.05)
    assert summary["wind"]["turbulence"] == "light" and summary["wind"]["band"] == 0.05
    for v in summary["vehicles"]:
        assert v["encircles"] and v["converged"], v
        assert v["ground_distance_min"] < v["radius_expected"] < v["ground_distance_max"]
        lo, hi = ranges[v["id"]]
        assert lo <= v["airspeed_min"] < v["airspeed_max"] <= hi
        assert 0.0 < v["bank_peak_deg"] <= 35.0
