import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mission.guidance.cc_path import cc_arc_turn_rate
from mission.guidance.leader import PHASE_APPROACH, PHASE_HOLD, PHASE_JOIN, leader_next_phase, leader_turn_rate


def _fly(x, y, g, v, R, s, lo, hi, T, dt=0.01, speed_noise=0.0, lag=0.0, seed=0):
    """Euler flight of the closed-loop leader, optionally with a first-order roll lag and speed wobble."""
    rng = np.random.default_rng(seed)
    phase, u_act = PHASE_JOIN, 0.0
    for k in range(int(T / dt)):
        phase = leader_next_phase(phase, x, y, g, v, 0.0, 0.0, R, s, lo, hi)
        u_cmd = leader_turn_rate(phase, x, y, g, v, 0.0, 0.0, R, s, lo, hi)
        u_act = u_cmd if lag == 0 else u_act + dt / lag * (u_cmd - u_act)
        vk = v * (1.0 + speed_noise * math.sin(0.3 * k * dt + rng.uniform()))
        x, y, g = x + dt * vk * math.cos(g), y + dt * vk * math.sin(g), g + dt * u_act
    return x, y, g, phase


def test_replanned_cc_arc_is_constant_along_the_ideal_arc():
    # On ideal kinematics the closed-loop re-plan reproduces the open-loop CC path.
    x, y, g, v = 2.0, 1.0, -2.53, 28.0
    u0 = cc_arc_turn_rate(x, y, g, v, 0.0, 0.0, 20.0, -1.0)
    dt = 1e-3
    for _ in range(300):
        x, y, g = x + dt * v * math.cos(g), y + dt * v * math.sin(g), g + dt * u0
        assert math.isclose(cc_arc_turn_rate(x, y, g, v, 0.0, 0.0, 20.0, -1.0), u0, rel_tol=1e-3)


def _limits(v, left_deg, right_deg):
    return -9.80665 * math.tan(math.radians(right_deg)) / v, 9.80665 * math.tan(math.radians(left_deg)) / v


def _joins_and_holds(x, y, g, s, left_deg, right_deg, R=150.0, v=25.0, T=300.0):
    lo, hi = _limits(v, left_deg, right_deg)
    x, y, g, phase = _fly(x, y, g, v, R, s, lo, hi, T=T, dt=0.1)
    # Euler at dt 0.1 s itself leaves ~0.8 m (0.55% R) on the orbit (its half-step heading lag;
    # it halves with dt), so 1% R is a real bound here.
    assert phase == PHASE_HOLD
    assert abs(math.hypot(x, y) - R) < 0.01 * R


coords = st.floats(-300, 300)
headings = st.floats(-math.pi, math.pi)


@settings(max_examples=20, deadline=None)
@given(coords, coords, headings, st.sampled_from([1.0, -1.0]))
def test_leader_joins_and_holds_orbit_from_anywhere(x, y, g, s):
    _joins_and_holds(x, y, g, s, 35.0, 35.0)


# A damaged aileron: 35 deg one way, 12 deg the other (at 25 m/s the weak side's tightest circle
# is 300 m, so a 150 m orbit is only flyable on the strong side; mirrored both ways).
@settings(max_examples=20, deadline=None)
@given(coords, coords, headings, st.sampled_from([(35.0, 12.0, 1.0), (12.0, 35.0, -1.0)]))
def test_leader_joins_and_holds_orbit_from_anywhere_with_asymmetric_limits(x, y, g, case):
    left, right, s = case
    _joins_and_holds(x, y, g, s, left, right)


@pytest.mark.parametrize(
    "x, y, g, s, left, right, R",
    [
        # Found by hypothesis: the unique CC path from here is a 1.2-1.4 km wide loop of ~8.5 km
        # (nearly a full turn round the orbit) that the old law flew for ~290 s.
        (231.0, -258.0, -0.5, 1.0, 35.0, 35.0, 150.0),
        (233.0, -258.0, -0.5, 1.0, 35.0, 35.0, 150.0),
        # The old vector field, weak side 12 deg: circled right at 300 m about the target forever.
        (269.2, 238.6, -0.670, 1.0, 35.0, 12.0, 150.0),
        # Orbit on the weak side (CW at 400 m): always turning the quicker (strong) way round, a
        # tempting fix for the case above, locks it in a 91 m left circle about the target.
        (22.9, -61.1, 1.134, -1.0, 35.0, 12.0, 400.0),
    ],
)
def test_leader_joins_from_the_starts_that_broke_it(x, y, g, s, left, right, R):
    _joins_and_holds(x, y, g, s, left, right, R=R)


@settings(max_examples=200, deadline=None)
@given(
    st.sampled_from([PHASE_JOIN, PHASE_HOLD, PHASE_APPROACH]),
    coords,
    coords,
    headings,
    st.sampled_from([1.0, -1.0]),
    st.sampled_from([(35.0, 35.0), (35.0, 12.0), (12.0, 35.0)]),
)
def test_phase_update_is_idempotent(phase, x, y, g, s, limits):
    # The batch kernel re-evaluates a step's phase at chunk boundaries (numba_engine).
    lo, hi = _limits(25.0, *limits)
    once = leader_next_phase(phase, x, y, g, 25.0, 0.0, 0.0, 150.0, s, lo, hi)
    assert leader_next_phase(once, x, y, g, 25.0, 0.0, 0.0, 150.0, s, lo, hi) == once


def test_leader_holds_orbit_despite_roll_lag_and_speed_changes():
    v, R = 30.0, 300.0
    lim = 9.80665 * math.tan(math.radians(30)) / v
    x, y, g, phase = _fly(
        -400.0, 150.0, -math.pi / 2, v, R, 1.0, -lim, lim, T=600.0, dt=0.02, speed_noise=0.05, lag=1.0
    )
    assert phase == PHASE_HOLD
    assert abs(math.hypot(x, y) - R) < 0.03 * R
