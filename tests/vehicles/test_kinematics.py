"""Pure kinematics: turn physics, asymmetric clipping, roll rate, wind, batch == single."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vehicles import kinematics as kin
from vehicles import loiter
from vehicles.errors import VehicleConfigError
from vehicles.limits import G_MPS2, wrap

LIMITS = kin.AirframeLimits(
    bank_left_rad=math.radians(35), bank_right_rad=math.radians(12), roll_rate_radps=math.radians(90)
)


def fly(state, bank_cmd, seconds, dt=0.02, wind=(0.0, 0.0), limits=LIMITS):
    for _ in range(int(round(seconds / dt))):
        state = kin.step(state, bank_cmd, state[..., kin.V], state[..., kin.U], dt, limits, wind)
    return state


def start(psi=0.0, v=20.0):
    return np.array([0.0, 0.0, 100.0, psi, 0.0, v])


def test_straight_flight_covers_v_times_t_along_the_heading():
    end = fly(start(psi=math.radians(30)), 0.0, 10.0)
    assert end[kin.E] == pytest.approx(200 * math.sin(math.radians(30)), abs=1e-6)
    assert end[kin.N] == pytest.approx(200 * math.cos(math.radians(30)), abs=1e-6)


@pytest.mark.parametrize("bank_deg", [-30.0, -10.0, 8.0])
def test_steady_turn_rate_is_g_tan_phi_over_v(bank_deg):
    s = fly(start(), math.radians(bank_deg), 2.0)
    before = s[kin.PSI]
    s2 = fly(s, math.radians(bank_deg), 1.0)
    rate = wrap(s2[kin.PSI] - before) / 1.0
    assert rate == pytest.approx(G_MPS2 * math.tan(math.radians(bank_deg)) / 20.0, rel=1e-6)


@pytest.mark.parametrize("command_deg, held_deg", [(-80.0, -35.0), (80.0, 12.0)])
def test_bank_is_clipped_to_each_sides_physical_limit(command_deg, held_deg):
    s = fly(start(), math.radians(command_deg), 3.0)
    assert math.degrees(s[kin.PHI]) == pytest.approx(held_deg)


def test_bank_moves_at_most_roll_rate_per_second():
    s = kin.step(start(), math.radians(-35), 20.0, 100.0, 0.1, LIMITS)
    assert math.degrees(s[kin.PHI]) == pytest.approx(-9.0)


def test_wind_drifts_the_track_not_the_heading():
    end = fly(start(psi=0.0), 0.0, 10.0, wind=(3.0, 0.0))
    assert end[kin.E] == pytest.approx(30.0)
    assert end[kin.PSI] == pytest.approx(0.0)


def test_exact_arc_closes_a_full_circle():
    bank = math.radians(-30)
    s = fly(start(), bank, 1.0)  # settle the bank first
    period = 2 * math.pi / abs(kin.yaw_rate(bank, 20.0))
    centre_probe = fly(s, bank, period, dt=period / 500)
    assert np.hypot(centre_probe[kin.E] - s[kin.E], centre_probe[kin.N] - s[kin.N]) < 1e-6 * 20 * period


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(-1.5, 1.5), min_size=1, max_size=8),
    st.floats(5.0, 40.0),
)
def test_batch_equals_one_by_one(banks, speed):
    n = len(banks)
    rng = np.random.default_rng(n)
    states = np.column_stack(
        [
            rng.normal(size=(n, 2)) * 50,
            np.full(n, 100.0),
            rng.uniform(-3, 3, n),
            rng.uniform(-0.2, 0.2, n),
            np.full(n, speed),
        ]
    )
    cmds = np.asarray(banks)
    batch = kin.step(states, cmds, speed, 100.0, 0.02, LIMITS)
    single = np.stack([kin.step(states[i], cmds[i], speed, 100.0, 0.02, LIMITS) for i in range(n)])
    np.testing.assert_allclose(batch, single, rtol=1e-12, atol=1e-12)
    assert np.all(batch[:, kin.PHI] <= LIMITS.bank_right_rad + 1e-12)
    assert np.all(batch[:, kin.PHI] >= -LIMITS.bank_left_rad - 1e-12)


def test_limits_refuse_impossible_banks():
    with pytest.raises(VehicleConfigError, match="bank_right_rad"):
        kin.AirframeLimits(bank_left_rad=0.5, bank_right_rad=math.pi / 2)


def test_loiter_field_brings_a_damaged_aircraft_onto_its_circle():
    direction, radius = loiter.loiter_plan(60.0, 20.0, LIMITS.bank_left_rad, LIMITS.bank_right_rad)
    assert direction == 1  # stronger left bank: counter-clockwise orbit
    s = np.array([300.0, -200.0, 100.0, 0.3, 0.0, 20.0])
    distances = []
    for i in range(int(120 / 0.02)):
        if i % 5 == 0:
            course = math.pi / 2 - s[kin.PSI]
            u = float(loiter.loiter_turn_rate(s[:2], course, 20.0, radius, direction))
            bank = float(kin.bank_for_yaw_rate(-u, 20.0))
        s = kin.step(s, bank, 20.0, 100.0, 0.02, LIMITS)
        distances.append(math.hypot(s[0], s[1]))
    tail = np.array(distances[-1000:])
    assert np.all(np.abs(tail - radius) < 0.05 * radius)


@settings(max_examples=300, deadline=None)
@given(
    psi=st.floats(-4.0, 4.0),
    phi=st.floats(-0.6, 0.6),
    v=st.floats(10.0, 60.0),
    up=st.floats(0.0, 300.0),
    bank_cmd=st.floats(-1.5, 1.5),
    v_cmd=st.floats(10.0, 60.0),
    up_cmd=st.floats(0.0, 300.0),
    dt=st.sampled_from([0.005, 0.02, 0.1]),
    wind=st.tuples(st.floats(-10.0, 10.0), st.floats(-10.0, 10.0)),
)
def test_one_aircraft_steps_as_a_batch_of_one_does(psi, phi, v, up, bank_cmd, v_cmd, up_cmd, dt, wind):
    # One aircraft takes the plain-float arithmetic, a batch numpy's: the same formula, so the
    # same numbers (to rounding: numpy's and libm's sin/cos may differ in the last bit).
    state = np.array([120.0, -40.0, up, psi, phi, v])
    one = kin.step(state, bank_cmd, v_cmd, up_cmd, dt, LIMITS, wind)
    batch = kin.step(state[None, :], np.array([bank_cmd]), np.array([v_cmd]), np.array([up_cmd]), dt, LIMITS, wind)
    assert one.shape == (kin.STATE_SIZE,)
    np.testing.assert_allclose(one, batch[0], rtol=0.0, atol=1e-12)


@given(
    psi=st.floats(-4.0, 4.0), v=st.floats(10.0, 60.0), wind=st.tuples(st.floats(-10.0, 10.0), st.floats(-10.0, 10.0))
)
def test_one_aircraft_has_the_ground_velocity_of_a_batch_of_one(psi, v, wind):
    state = np.array([0.0, 0.0, 100.0, psi, 0.0, v])
    one = kin.ground_velocity_enu(state, wind)
    np.testing.assert_allclose(one, kin.ground_velocity_enu(state[None, :], wind)[0], rtol=0.0, atol=1e-12)
