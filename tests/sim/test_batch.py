import numpy as np
import pytest

from mission.plan import build_plan
from mission.scenario import load_scenario, scenario_from_dict
from mission.sim.montecarlo import random_plans
from mission.sim.numba_engine import integrate_numba
from mission.sim.numpy_engine import integrate_numpy
from mission.sim.problem import problem_from_plans
from mission.sim.run import simulate, simulate_many
from tests.conftest import CONFIG


def _summary(name, **kw):
    plan = build_plan(load_scenario(CONFIG / name))
    return simulate(plan, kw.get("duration", plan.scenario.sim.duration_s), plan.scenario.sim.dt_s)[0]


def test_case1_converges_with_lemma2_radii_and_common_rate():
    s = _summary("case1.toml")
    assert s["converged"]
    by_id = {v["id"]: v for v in s["vehicles"]}
    omega = by_id[1]["turn_rate_expected"]
    assert abs(abs(omega) - 28.0 / 20.0) < 1e-9
    for vid, speed in ((2, 35.0), (3, 50.0), (4, 18.0), (5, 22.0)):
        v = by_id[vid]
        assert v["converged"]
        assert v["radius_final"] == pytest.approx(speed / abs(omega), rel=1e-3)  # |P_i| = (v_i/v_j)|P_j|
        assert v["turn_rate_final"] == pytest.approx(omega, rel=1e-3)


def test_case1_with_paper_gains_reports_not_converged():
    s = _summary("case1_unstable.toml")
    assert not s["converged"]
    bad = {v["id"] for v in s["vehicles"] if not v["converged"]}
    assert bad == {2, 3}


def test_case2_reproduces_two_formations():
    s = _summary("case2.toml")
    assert s["converged"]
    roots = {v["id"]: v["root_leader"] for v in s["vehicles"]}
    assert roots == {1: 1, 2: 1, 3: 1, 4: 6, 5: 6, 6: 6}
    by_id = {v["id"]: v for v in s["vehicles"]}
    assert by_id[6]["radius_final"] == pytest.approx(49.28, abs=0.01)  # Proposition 1
    assert by_id[4]["turn_rate_final"] == pytest.approx(by_id[6]["turn_rate_final"], rel=1e-3)
    assert by_id[2]["turn_rate_final"] == pytest.approx(by_id[1]["turn_rate_final"], rel=1e-3)


def test_realistic_scenario_converges():
    assert _summary("realistic.toml")["converged"]


def _random_scenarios(n, seed):
    return random_plans(n, 5, seed=seed)


def test_batch_equals_one_by_one():
    plans = _random_scenarios(6, seed=3)
    batch = simulate_many(plans, 20.0, 0.01)
    single = [simulate(p, 20.0, 0.01)[0] for p in plans]
    assert batch == single


def test_numba_kernel_equals_numpy_reference():
    plans = _random_scenarios(4, seed=5)
    problem = problem_from_plans(plans)
    a = integrate_numba(problem, 10.0, 0.01, trace_every=50)
    b = integrate_numpy(problem, 10.0, 0.01, trace_every=50)
    for name in ("x", "y", "gamma", "turn_rate", "last_out_s", "saturated_s", "trace_x", "trace_u"):
        assert np.allclose(getattr(a, name), getattr(b, name), rtol=1e-9, atol=1e-9), name


def test_rk4_is_fourth_order_on_the_closed_loop():
    # A smooth run (leader on its orbit from t = 0, wide limits): no phase switch or clipping
    # whose timing depends on dt, so the global error must fall ~16x per halving of dt.
    raw = {
        "schema": 1,
        "world": {"target": [0.0, 0.0], "origin": {"lat": 47.0, "lon": 8.0}},
        "guidance": {"c1": 1.0, "c2": 0.8},
        "defaults": {"turn_rate_limits": [-50.0, 50.0]},
        "vehicle": [
            {
                "id": 1,
                "role": "leader",
                "position": [20.0, 0.0],
                "gamma": 1.5708,
                "speed": 28.0,
                "orbit_radius": 20.0,
                "orbit_direction": "ccw",
            },
            {"id": 2, "role": "follower", "position": [40.0, -30.0], "gamma": 2.0, "speed": 35.0},
            {"id": 3, "role": "follower", "position": [-30.0, 10.0], "gamma": -1.0, "speed": 22.0},
        ],
    }
    problem = problem_from_plans([build_plan(scenario_from_dict(raw, source="<rk4>"))])
    ref = integrate_numba(problem, 3.0, 0.00125)
    errs = [np.abs(integrate_numba(problem, 3.0, dt).x - ref.x).max() for dt in (0.02, 0.01)]
    assert errs[1] < errs[0] / 12, errs


def test_saturation_is_left_in_finite_time():
    # Follower starts facing away with a huge heading error: it saturates, then must leave it
    # since u_min < omega < u_max (Theorem 3).
    raw = {
        "schema": 1,
        "world": {"target": [0.0, 0.0], "origin": {"lat": 47.0, "lon": 8.0}},
        "guidance": {"c1": 2.0, "c2": 0.6},
        "vehicle": [
            {
                "id": 1,
                "role": "leader",
                "position": [20.0, 0.0],
                "gamma": 1.5708,
                "speed": 20.0,
                "orbit_radius": 20.0,
                "orbit_direction": "ccw",
                "turn_rate_limits": [-2.0, 2.0],
            },
            {
                "id": 2,
                "role": "follower",
                "position": [60.0, 0.0],
                "gamma": -1.5708,
                "speed": 25.0,
                "turn_rate_limits": [-1.5, 1.2],
            },
        ],
    }
    plan = build_plan(scenario_from_dict(raw, source="<sat>"))
    summary, result = simulate(plan, 200.0, 0.01, traces=True)
    follower = result.trace_u[:, 1]
    clipped = np.isclose(follower, 1.2) | np.isclose(follower, -1.5)
    assert clipped[:50].any(), "the test scene should start saturated"
    assert not clipped[len(clipped) // 2 :].any()
    assert summary["vehicles"][1]["saturated_s"] > 0
    assert summary["converged"]


def test_closed_loop_is_invariant_under_rotating_the_whole_scene():
    base = _random_scenarios(1, seed=21)[0].scenario
    theta = 1.1
    c, s = np.cos(theta), np.sin(theta)

    def rotated(sc):
        vehicles = []
        for v in sc.vehicles:
            x, y = v.position_m
            d = {
                "id": v.id,
                "role": v.role,
                "position": [float(c * x - s * y), float(s * x + c * y)],
                "gamma": float(v.gamma_rad + theta),
                "speed": v.speed_mps,
                "turn_rate_limits": list(v.turn_rate_limits),
            }
            if v.is_leader:
                d["orbit_radius"] = v.orbit_radius_m
            vehicles.append(d)
        raw = {
            "schema": 1,
            "world": {"target": [0.0, 0.0], "origin": {"lat": 47.0, "lon": 8.0}},
            "guidance": {"c1": sc.guidance.c1, "c2": sc.guidance.c2},
            "vehicle": vehicles,
        }
        return build_plan(scenario_from_dict(raw, source="<rot>"))

    plan = build_plan(base)
    a, ra = simulate(plan, 15.0, 0.01)
    b, rb = simulate(rotated(base), 15.0, 0.01)
    assert [v["out_neighbour"] for v in a["vehicles"]] == [v["out_neighbour"] for v in b["vehicles"]]
    assert np.allclose(ra.radius, rb.radius, rtol=1e-6, atol=1e-6)
    assert np.allclose(ra.turn_rate, rb.turn_rate, rtol=1e-6, atol=1e-6)


@pytest.mark.slow  # the numpy reference over the whole Case 1 run: ~10 s alone
def test_kernel_agrees_with_numpy_reference_over_case1():
    # Issue 11's bound: <= 1e-9 rad / 1e-6 m over the whole Case 1 run, sampled every 0.1 s.
    # (The kernel carries heading cos/sin by small-angle rotations; the reference calls libm.)
    plan = build_plan(load_scenario(CONFIG / "case1.toml"))
    problem = problem_from_plans([plan])
    duration, dt = plan.scenario.sim.duration_s, plan.scenario.sim.dt_s
    a = integrate_numba(problem, duration, dt, trace_every=10)
    b = integrate_numpy(problem, duration, dt, trace_every=10)
    assert np.max(np.abs(a.trace_x - b.trace_x)) <= 1e-6
    assert np.max(np.abs(a.trace_y - b.trace_y)) <= 1e-6
    assert np.max(np.abs(a.gamma - b.gamma)) <= 1e-9
    assert np.array_equal(a.last_out_s, b.last_out_s) and np.array_equal(a.saturated_s, b.saturated_s)


def test_kernel_results_do_not_depend_on_threads_or_tiles():
    import numba

    from mission.sim import numba_engine

    plans = _random_scenarios(40, seed=8)
    problem = problem_from_plans(plans)
    assert len(numba_engine.tile_bounds(problem)) > 2  # several tiles, so threads share them out
    threads = numba.get_num_threads()
    runs = []
    try:
        for n in sorted({1, numba.config.NUMBA_NUM_THREADS}):
            numba.set_num_threads(n)
            runs.append(integrate_numba(problem, 5.0, 0.01, trace_every=25))
    finally:
        numba.set_num_threads(threads)
    # One scenario alone is one tile; in the batch it shares a tile with others.
    alone = integrate_numba(problem_from_plans(plans[7:8]), 5.0, 0.01)
    for r in runs[1:] + [alone]:
        sl = slice(35, 40) if r is alone else slice(None)
        for name in ("x", "y", "gamma", "turn_rate", "last_out_s", "saturated_s"):
            assert np.array_equal(getattr(r, name), getattr(runs[0], name)[sl]), name
    assert all(np.array_equal(r.trace_x, runs[0].trace_x) for r in runs[1:])


def test_kernel_falls_back_to_libm_when_a_stage_can_turn_more_than_the_polynomial_covers():
    # dt 0.05 with limits [-8, 4] rad/s: up to 0.4 rad per step, beyond SMALL_ANGLE_RAD.
    problem = problem_from_plans(_random_scenarios(2, seed=11))
    a = integrate_numba(problem, 10.0, 0.05)
    b = integrate_numpy(problem, 10.0, 0.05)
    assert np.allclose(a.x, b.x, rtol=1e-9, atol=1e-9) and np.allclose(a.gamma, b.gamma, rtol=1e-9, atol=1e-9)


def test_kernel_cache_is_keyed_on_the_guidance_it_inlines(tmp_path):
    # numba keys its on-disk cache on the kernel's own file; the law lives in mission/guidance.
    from mission.sim import numba_engine

    sources = {p.name for p in numba_engine.guidance_sources()}
    assert {"demand.py", "leader.py", "cc_path.py", "follower.py", "angles.py", "limits.py"} <= sources
    locator = numba_engine._integrate_tile._cache._impl.locator
    assert type(locator).__name__.startswith("GuidanceKeyed")
    assert locator.get_source_stamp()[1] == numba_engine.sources_digest(numba_engine.guidance_sources())
    # A one-character edit of the law changes the stamp, so the cached kernel is recompiled.
    copies = []
    for p in numba_engine.guidance_sources():
        copies.append(tmp_path / p.name)
        copies[-1].write_bytes(p.read_bytes())
    before = numba_engine.sources_digest(copies)
    leader = tmp_path / "leader.py"
    leader.write_text(leader.read_text().replace("JOIN_BAND = 0.05", "JOIN_BAND = 0.06"))
    assert numba_engine.sources_digest(copies) != before
