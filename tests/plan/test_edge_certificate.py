"""The edge certificate with the aircraft in it (mission.guidance.edge_model, mission.plan.certificate)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mission.guidance.edge_model import edge_batch, lagged_jacobians
from mission.guidance.stability import edge_stability
from mission.plan.certificate import DISTURBANCE_RAD, MAX_DEMAND_SLOPE, EdgeContext, certify_edge, certify_grid
from mission.plan.gains import Edge

speeds = st.floats(12.0, 40.0)
rel = st.floats(0.1, 10.0)
rates = st.floats(0.05, 0.5)


@given(speeds, speeds, rates, st.sampled_from([1.0, -1.0]), rel, rel)
def test_without_lag_the_batch_certificate_is_the_three_state_one(vi, vj, w, s, a, b):
    omega = s * w
    ref = edge_stability(vi, vj, omega, a * w, b * w)["max_real"]
    got = edge_batch(vi, vj, omega, [a * w], [b * w]).decay[0]
    if math.isinf(ref):
        assert math.isinf(got)
    else:
        assert got == pytest.approx(-ref, rel=1e-4, abs=1e-7)


@given(speeds, speeds, rates, rel, rel)
def test_the_lag_model_reduces_to_todays_as_tau_goes_to_zero(vi, vj, w, a, b):
    """Three eigenvalues tend to the 3-state ones, the fourth to -1/tau."""
    today = edge_batch(vi, vj, w, [a * w], [b * w])
    if not np.isfinite(today.decay[0]):
        return
    e1, e2, r = today.e1, today.e2, today.r
    tau = 1e-5
    lam3 = np.sort_complex(np.linalg.eigvals(lagged_jacobians(e1, e2, r, vi, vj, [a * w], [b * w], 0.0))[0])
    lam4 = np.linalg.eigvals(lagged_jacobians(e1, e2, r, vi, vj, [a * w], [b * w], tau))[0]
    fast = np.argmin(lam4.real)
    assert lam4[fast].real == pytest.approx(-1.0 / tau, rel=1e-2)
    slow = np.sort_complex(np.delete(lam4, fast))
    scale = 1.0 + np.abs(lam3).max()
    assert np.abs(slow - lam3).max() < 1e-3 * scale
    assert edge_batch(vi, vj, w, [a * w], [b * w], tau).decay[0] == pytest.approx(today.decay[0], abs=1e-3 * scale)


@given(speeds, speeds, rates, rel, rel)
def test_the_lap_forcing_gain_is_continuous_in_the_lag(vi, vj, w, a, b):
    g0 = edge_batch(vi, vj, w, [a * w], [b * w]).forcing_gain[0]
    g1 = edge_batch(vi, vj, w, [a * w], [b * w], 1e-6).forcing_gain[0]
    if np.isfinite(g0) and g0 < 1e6:
        assert g1 == pytest.approx(g0, rel=1e-3, abs=1e-6)


def test_a_slow_roll_destabilises_gains_that_are_stable_without_it():
    """Large gains fight the roll response: stable at tau = 0, unstable at a JSBSim-like lag."""
    w = 0.1
    no_lag = edge_batch(30.0, 30.0, w, [3.0], [2.0]).decay[0]
    lagged = edge_batch(30.0, 30.0, w, [3.0], [2.0], 2.0).decay[0]
    assert no_lag > 0 > lagged


def _ctx(c_limits=(-0.2, 0.2), forcing=0.0, tau=0.3):
    return EdgeContext(Edge(2, 1, 30.0, 30.0, 0.1), tau, *c_limits, forcing)


def test_the_saturation_margin_is_the_headroom_less_a_disturbance_and_the_forcing():
    c = certify_edge(_ctx(forcing=0.02), 0.05, 0.1)
    assert c.headroom == pytest.approx(0.1)
    slope = 0.05 + 0.1 * abs(math.cos(edge_batch(30.0, 30.0, 0.1, [0.05], [0.1], 0.3).e2[0]))
    assert c.disturbance_demand == pytest.approx(slope * DISTURBANCE_RAD)
    assert c.forcing_demand == pytest.approx(c.forcing_gain * 0.02)
    assert c.margin == pytest.approx(0.1 - slope * DISTURBANCE_RAD - c.forcing_demand)


def test_gains_too_large_for_the_limits_are_not_certified_and_say_why():
    c = certify_edge(_ctx(c_limits=(-0.12, 0.12)), 0.5, 0.5)
    assert c.decay > 0 and not c.certified
    assert any("saturation margin" in f for f in c.failures())


def test_a_steep_law_fails_the_timing_margin_even_when_stable_and_unsaturated():
    """C2 = 1.22 (the pair the refinement once gave the built-in's follower 4): stable, damped and
    inside wide limits, but its slope turns state-age jitter into rate ripple beyond the band."""
    ctx = _ctx(c_limits=(-1.0, 1.0))
    steep, gentle = certify_edge(ctx, 0.0246, 1.219), certify_edge(ctx, 0.1104, 0.2013)
    assert steep.decay > 0 and steep.damping >= 0.2 and steep.margin >= 0
    assert steep.demand_slope > MAX_DEMAND_SLOPE and not steep.certified
    assert any("law slope" in f for f in steep.failures())
    assert gentle.certified and gentle.timing_margin == pytest.approx(MAX_DEMAND_SLOPE - gentle.demand_slope)
    _, _, ok = certify_grid(ctx, [0.0246, 0.1104], [1.219, 0.2013])
    assert list(ok) == [False, True]  # the designer's vectorised form agrees


def test_roll_lag_comes_from_the_airframe():
    from mission.plan.roll_lag import roll_lag_s
    from mission.scenario import load_scenario
    from vehicles.registry import MOCK_ROLL_RATE_DPS

    sc = load_scenario("mission/scenario/builtin.toml")
    v2, v3 = sc.vehicle(2), sc.vehicle(3)  # 30/30 degrees, and the damaged 35/12
    assert roll_lag_s(v2, "mock", 20.0) == pytest.approx(30.0 / MOCK_ROLL_RATE_DPS + 0.025)
    assert roll_lag_s(v3, "mock", 20.0) > roll_lag_s(v2, "mock", 20.0)
    assert roll_lag_s(v2, "jsbsim", 20.0) > roll_lag_s(v2, "mock", 20.0)  # the bank loop's slew
    with pytest.raises(ValueError):
        roll_lag_s(v2, "xplane", 20.0)


def test_no_lap_forcing_in_still_air_or_under_the_ground_frame_law():
    import dataclasses

    from mission.plan import build_plan
    from mission.plan.certificate import lap_forcing
    from mission.scenario import load_scenario
    from mission.scenario.model import WindSettings

    sc = load_scenario("mission/scenario/builtin.toml")
    assert lap_forcing(build_plan(sc), 1) == 0.0
    windy = dataclasses.replace(sc, wind=WindSettings(6.0, 250.0, 8.0))
    assert lap_forcing(build_plan(windy), 1) == 0.0  # ground mode: the edge model is exact
    air = dataclasses.replace(windy, guidance=dataclasses.replace(sc.guidance, wind_mode="air"))
    assert lap_forcing(build_plan(air), 1) == pytest.approx(2 * 8.0 / 300.0)
