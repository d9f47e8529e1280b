"""The agent's course hold: the course error estimated from the GPS course (mission.agent.course_hold)."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mission.agent.core import AgentCore, OwnState, params_from_plan
from mission.agent.course_hold import (
    MAX_COURSE_ERROR_RAD,
    MAX_GAP_S,
    MIN_GROUND_SPEED_MPS,
    CourseErrorEstimate,
    next_course_error,
)
from mission.agent.wind_steer import steer_in_wind, wind_steer_params
from mission.guidance.wind import COURSE_HOLD_GAIN, course_error_decay, wind_vector_enu
from mission.plan import build_plan
from mission.scenario import load_scenario
from tests.conftest import CONFIG
from vehicles import kinematics

# A real autopilot's roll loop is about first order with ~0.5 s (ArduPlane RLL2SRV_TCONST's
# default), its speed loop follows an airspeed setpoint with the agent's assumed ~2 s.
ROLL_TAU_S = 0.5
TECS_TAU_S = 2.0


def _fly(wind_mps: float, roll_tau_s: float, gust_at_s: float | None = None, gust_en=(0.0, 0.0), duration_s=60.0):
    """Leader 1 of config/wind.toml on its orbit, steered by its AgentCore at 20 Hz through the
    mock's kinematics (90 deg/s roll rate) with a first-order roll lag ``roll_tau_s`` and a
    first-order speed loop; a step gust ``gust_en`` (m/s east, north) from ``gust_at_s`` on.
    Rows: (t, course error, course, gust on)."""
    plan = build_plan(load_scenario(CONFIG / "wind.toml"))
    core = AgentCore(params_from_plan(plan, 1))
    r, d = plan.vehicle(1).orbit_radius, plan.vehicle(1).orbit_direction
    v = core.p.wind.ground_speed_mps
    we, wn = wind_vector_enu(wind_mps, 250.0)
    chi = d * math.pi / 2  # at (r, 0) on the orbit
    ae, an = v * math.cos(chi) - we, v * math.sin(chi) - wn
    state = np.array([r, 0.0, 100.0, math.atan2(ae, an), 0.0, math.hypot(ae, an)])
    limits = kinematics.AirframeLimits(math.radians(30.0), math.radians(30.0))
    dt, sub = 0.05, 5
    t, bank, rows = 0.0, 0.0, []
    for _ in range(int(round(duration_s / dt))):
        on = gust_at_s is not None and t >= gust_at_s
        wind = (we + gust_en[0], wn + gust_en[1]) if on else (we, wn)
        ve, vn = kinematics.ground_velocity_enu(state, wind)
        course = math.atan2(vn, ve)
        own = OwnState(t, state[0], state[1], course, state[5], 0.0, math.hypot(ve, vn), math.pi / 2 - state[3])
        cmd = core.step(own, {})
        assert cmd.course_error_rad == core.course_error_rad  # what the flight log records as "ce"
        rows.append((t, core.course_error_rad, course, on))
        h = dt / sub
        for _ in range(sub):
            bank = cmd.bank_rad if roll_tau_s == 0 else bank + (cmd.bank_rad - bank) * (1 - math.exp(-h / roll_tau_s))
            speed = state[5] + (cmd.airspeed_mps - state[5]) * h / TECS_TAU_S
            state = kinematics.step(state, bank, speed, 100.0, h, limits, wind)
            t += h
    return np.array(rows)


@pytest.mark.parametrize("wind_mps", [0.0, 6.5])
def test_still_air_and_steady_wind_leave_the_course_error_near_zero(wind_mps):
    rows = _fly(wind_mps, ROLL_TAU_S)
    settled = np.abs(rows[rows[:, 0] > 10.0, 1])
    # The roll and speed lags' transients at the start, then nothing: a gust swing is ~0.1 rad.
    assert np.abs(rows[:, 1]).max() < 0.05
    assert settled.max() < 1e-3


@pytest.mark.parametrize(("roll_tau_s", "band"), [(0.0, 0.05), (ROLL_TAU_S, 0.25)])
def test_a_step_gust_swing_decays_like_the_engines_course_error(roll_tau_s, band):
    rows = _fly(6.5, roll_tau_s, gust_at_s=30.0, gust_en=(0.0, 3.0), duration_s=40.0)
    i = int(np.argmax(rows[:, 3]))
    swing = math.remainder(rows[i, 2] - rows[i - 1, 2], math.tau)
    e0 = rows[i, 1]
    assert abs(swing) > 0.05 and e0 == pytest.approx(swing, abs=0.1 * abs(swing))  # the tick's own turn aside
    after = rows[i:, 0] - rows[i, 0]
    engines = e0 * np.exp(-COURSE_HOLD_GAIN * after)
    near = after <= 4.0
    # Without a roll lag the aircraft flies what it is told and the estimate is the engines' ce;
    # a roll lag holds it up at first, then the hold and the lag take it back faster.
    assert np.abs(rows[i:, 1] - engines)[near].max() <= band * abs(e0)
    assert abs(rows[i:, 1][after >= 6.0]).max() < 0.12 * abs(e0)


def test_a_perfect_aircraft_gives_exactly_the_engines_course_error():
    """Flying exactly the rate told, with a gust swing between two ticks: the engines' recurrence."""
    dt, u, swing = 0.05, 0.08, 0.11
    est, course, engine, decay = CourseErrorEstimate(), 1.0, 0.0, float(course_error_decay(dt))
    for k in range(200):
        if k == 40:
            course, engine = course + swing, engine + swing  # mission/sim/numpy_wind.py: ce = ce + dchi
        e = est.update(k * dt, course, 25.0)
        assert e == pytest.approx(engine, abs=1e-12)
        rate = u - COURSE_HOLD_GAIN * e
        est.told(rate)
        course += rate * dt
        engine *= decay


def test_steering_flies_the_hold_as_the_engines_and_tells_the_rate_it_can_get():
    sc = load_scenario(CONFIG / "wind.toml")
    p = wind_steer_params(sc, sc.vehicle(1))
    held = steer_in_wind(p, 0.05, 24.0, 22.0, 0.9, 1.0, course_error=0.08)
    plain = steer_in_wind(p, 0.05 - COURSE_HOLD_GAIN * 0.08, 24.0, 22.0, 0.9, 1.0)
    assert dataclasses.replace(held, course_error_rad=0.0) == plain and held.course_error_rad == 0.08
    assert held.course_rate_radps == pytest.approx(0.05 - COURSE_HOLD_GAIN * 0.08, abs=1e-12)
    clipped = steer_in_wind(p, 0.2, 24.0, 22.0, 0.9, 1.0, course_error=-0.3)  # past the bank limit
    assert clipped.saturated and 0.0 < clipped.course_rate_radps < 0.2 + COURSE_HOLD_GAIN * 0.3 - 0.05


def test_resets_gap_slow_course_missing_and_clock_back():
    def primed():
        est = CourseErrorEstimate()
        est.update(0.0, 0.0, 25.0)
        est.told(0.0)
        assert est.update(0.05, 0.1, 25.0) == pytest.approx(0.1)
        est.told(0.0)
        return est

    assert primed().update(0.05 + MAX_GAP_S + 0.01, 0.3, 25.0) == 0.0
    assert primed().update(0.1, 0.3, MIN_GROUND_SPEED_MPS - 0.1) == 0.0
    assert primed().update(0.1, None, 25.0) == 0.0
    assert primed().update(0.1, math.nan, 25.0) == 0.0
    assert primed().update(0.01, 0.3, 25.0) == 0.0
    est = primed()
    est.update(0.1, 0.1, 25.0)  # no rate told for this tick (not steered): the next starts again
    assert est.update(0.15, 0.3, 25.0) == 0.0
    est = primed()
    est.reset()
    assert est.update(0.1, 0.3, 25.0) == 0.0 and est.update(0.15, 0.3, 25.0) == 0.0  # nothing told since


def test_core_forgets_the_error_when_the_command_was_not_flown():
    plan = build_plan(load_scenario(CONFIG / "wind.toml"))
    core = AgentCore(params_from_plan(plan, 2))
    for k, course in enumerate((0.0, 0.2)):
        core.step(OwnState(k * 0.05, 0.0, 0.0, course, 30.0, 0.0, 30.0, course), {})
    assert core.course_error_rad != 0.0
    core.not_flown()
    assert core.course_error_rad == 0.0
    core.step(OwnState(0.1, 0.0, 0.0, 0.4, 30.0, 0.0, 30.0, 0.4), {})
    assert core.course_error_rad == 0.0


def test_still_air_scenario_has_no_course_hold():
    plan = build_plan(load_scenario(CONFIG / "realistic.toml"))
    core = AgentCore(params_from_plan(plan, 2))
    for k, course in enumerate((0.0, 0.2, 0.4)):
        cmd = core.step(OwnState(k * 0.05, 0.0, 0.0, course, 30.0, 0.0, 30.0, course), {})
        assert core.course_error_rad == 0.0 and cmd.course_error_rad is None  # the log's "ce": null


angles = st.floats(-1e3, 1e3)


@settings(max_examples=300, deadline=None)
@given(
    e=st.floats(-MAX_COURSE_ERROR_RAD, MAX_COURSE_ERROR_RAD),
    dt=st.floats(1e-3, MAX_GAP_S),
    prev=angles,
    now=angles,
    rate=st.floats(-2.0, 2.0),
    n=st.integers(-3, 3),
    m=st.integers(-3, 3),
)
def test_next_course_error_is_bounded_and_wrap_safe(e, dt, prev, now, rate, n, m):
    out = next_course_error(e, dt, prev, now, rate)
    assert abs(out) <= MAX_COURSE_ERROR_RAD
    turned = next_course_error(e, dt, prev + n * math.tau, now + m * math.tau, rate)
    assert math.remainder(turned - out, math.tau) == pytest.approx(0.0, abs=1e-9)


@settings(max_examples=200, deadline=None)
@given(
    start=angles,
    rate=st.floats(-0.5, 0.5),
    dts=st.lists(st.floats(0.01, MAX_GAP_S), min_size=2, max_size=60),
)
def test_an_aircraft_flying_what_it_is_told_keeps_a_zero_error(start, rate, dts):
    est, t, course = CourseErrorEstimate(), 0.0, start
    for dt in dts:
        assert abs(est.update(t, math.remainder(course, math.tau), 25.0)) < 1e-9
        est.told(rate)
        t, course = t + dt, course + rate * dt


@settings(max_examples=200, deadline=None)
@given(
    samples=st.lists(
        st.tuples(
            st.floats(-0.5, 2.0),
            st.one_of(st.none(), st.floats(allow_nan=True, allow_infinity=True)),
            st.one_of(st.none(), st.floats(0.0, 60.0)),
            st.floats(-5.0, 5.0),
        ),
        max_size=40,
    )
)
def test_the_estimate_stays_bounded_on_any_telemetry(samples):
    est, t = CourseErrorEstimate(), 0.0
    for dt, course, gs, rate in samples:
        t += dt
        e = est.update(t, course, gs)
        assert math.isfinite(e) and abs(e) <= MAX_COURSE_ERROR_RAD
        est.told(rate)
