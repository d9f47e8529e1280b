"""The SIMD-lanes kernel (mission.sim.lanes_engine): the numpy reference is its oracle, in still
air and in wind, and its results do not depend on the tile size or the thread count."""

import numba
import numpy as np
import pytest

from mission.plan import build_plan
from mission.scenario import load_scenario
from mission.sim.lanes_engine import integrate_lanes
from mission.sim.montecarlo import random_plans
from mission.sim.numpy_engine import integrate_numpy
from mission.sim.problem import problem_from_plans
from mission.sim.run import DEFAULT_ENGINE, engine_function
from mission.sim.wind_scenes import with_wind
from tests.conftest import CONFIG


def _windy(plans, speed, turbulence="none", mode="ground"):
    return [
        build_plan(with_wind(p.scenario, speed, 45.0 * k, turbulence, seed=k + 1, mode=mode))
        for k, p in enumerate(plans)
    ]


def _case1(wind=None):
    plan = build_plan(load_scenario(CONFIG / "case1.toml"))
    if wind is not None:
        plan = build_plan(with_wind(plan.scenario, wind, 250.0, "light", seed=3))
    return plan


@pytest.mark.slow  # the numpy reference over the whole Case 1 run
@pytest.mark.parametrize("wind", [None, 4.0])
def test_lanes_agree_with_numpy_reference_over_case1(wind):
    # Issue 27's bound: <= 1e-9 rad / 1e-6 m over the whole Case 1 run, still air and in wind.
    plan = _case1(wind)
    problem = problem_from_plans([plan])
    duration, dt = plan.scenario.sim.duration_s, plan.scenario.sim.dt_s
    a = integrate_lanes(problem, duration, dt, trace_every=10)
    b = integrate_numpy(problem, duration, dt, trace_every=10)
    assert np.max(np.abs(a.trace_x - b.trace_x)) <= 1e-6
    assert np.max(np.abs(a.trace_y - b.trace_y)) <= 1e-6
    assert np.max(np.abs(a.gamma - b.gamma)) <= 1e-9
    assert np.max(np.abs(a.trace_u - b.trace_u)) <= 1e-9
    assert np.array_equal(a.last_out_s, b.last_out_s) and np.array_equal(a.saturated_s, b.saturated_s)


@pytest.mark.parametrize("mode, turbulence", [("ground", "none"), ("air", "none"), ("ground", "moderate"),
                                              ("air", "severe")])  # fmt: skip
def test_lanes_equal_numpy_reference_in_wind(mode, turbulence):
    problem = problem_from_plans(_windy(random_plans(3, 5, seed=7), 6.0, turbulence, mode))
    a = integrate_lanes(problem, 10.0, 0.01, trace_every=50)
    b = integrate_numpy(problem, 10.0, 0.01, trace_every=50)
    for name in ("x", "y", "radius", "trace_x", "trace_y", "trace_airspeed"):
        assert np.allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-6), name
    for name in ("gamma", "turn_rate", "trace_u", "ground_speed"):
        assert np.allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-9), name
    for name in a.wind_books._fields:
        assert np.allclose(getattr(a.wind_books, name), getattr(b.wind_books, name), rtol=1e-9, atol=1e-9), name
    assert np.array_equal(a.saturated_s, b.saturated_s)


def test_lanes_fall_back_to_libm_beyond_the_small_angle():
    # dt 0.1 at the paper's limits turns more than SMALL_ANGLE_RAD per stage.
    problem = problem_from_plans(random_plans(2, 5, seed=11))
    a = integrate_lanes(problem, 10.0, 0.1)
    b = integrate_numpy(problem, 10.0, 0.1)
    assert np.allclose(a.x, b.x, rtol=0, atol=1e-6) and np.allclose(a.gamma, b.gamma, rtol=0, atol=1e-9)


@pytest.mark.parametrize("wind", [False, True])
def test_lanes_do_not_depend_on_tile_size_or_threads(wind):
    plans = random_plans(40, 5, seed=8)
    problem = problem_from_plans(_windy(plans, 5.0, "light") if wind else plans)
    threads = numba.get_num_threads()
    runs = []
    try:
        for n in sorted({1, numba.config.NUMBA_NUM_THREADS}):
            numba.set_num_threads(n)
            for size in (5, 64, 1000):  # one scenario a tile, several, one tile
                runs.append(integrate_lanes(problem, 5.0, 0.01, trace_every=25, tile_vehicles=size))
    finally:
        numba.set_num_threads(threads)
    for r in runs[1:]:
        for name in ("x", "y", "gamma", "turn_rate", "last_out_s", "saturated_s", "trace_x", "trace_u"):
            assert np.array_equal(getattr(r, name), getattr(runs[0], name)), name
        if wind:
            for name in runs[0].wind_books._fields:
                assert np.array_equal(getattr(r.wind_books, name), getattr(runs[0].wind_books, name)), name


def test_lanes_is_the_default_engine_and_the_others_stay_selectable():
    assert DEFAULT_ENGINE == "lanes" and engine_function("lanes") is integrate_lanes
    assert engine_function("numba").__name__ == "integrate_numba"
    assert engine_function("numpy").__name__ == "integrate_numpy"
