"""The fast heading rotation the batch kernel uses, and the guidance seam every consumer calls."""

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from mission.guidance.angles import SMALL_ANGLE_RAD, rotate_small, sin_cosm1_small, turn_error, wrap
from mission.guidance.cc_path import cc_arc_turn_rate
from mission.guidance.demand import turn_demand
from mission.guidance.follower import follower_demand
from mission.guidance.leader import PHASE_APPROACH, PHASE_HOLD, PHASE_JOIN, orbit_hold_turn_rate

small = st.floats(-SMALL_ANGLE_RAD, SMALL_ANGLE_RAD, allow_nan=False)
headings = st.floats(-math.pi, math.pi, allow_nan=False)
EPS = np.finfo(float).eps


@given(small)
def test_small_angle_polynomials_are_exact_to_rounding(a):
    s, cm1 = sin_cosm1_small(a)
    assert abs(s - math.sin(a)) <= EPS * abs(math.sin(a))  # within one ulp
    # cos(a) - 1 = -2 sin^2(a/2), free of the cancellation in cos(a) - 1.
    exact = -2.0 * math.sin(0.5 * a) ** 2
    assert abs(cm1 - exact) <= 2 * EPS * abs(exact) + 1e-300


limits = st.tuples(st.floats(-5.0, -0.01), st.floats(0.01, 5.0))
dirs = st.sampled_from([1.0, -1.0])


@given(st.floats(-50.0, 50.0), limits, dirs)
def test_turn_error_is_the_same_angle_turned_the_chosen_way(a, lim, s):
    lo, hi = lim
    e = turn_error(a, lo, hi, s)
    assert abs(math.remainder(e - a, 2 * math.pi)) < 1e-9  # the same heading change
    against, along = (-lo, hi) if s > 0 else (hi, -lo)
    cut = math.pi * min(1.0, 2 * against / (against + along))
    # Against the direction at most the cut, never beyond half a turn; the rest goes with it.
    assert -cut - 1e-9 <= s * e < 2 * math.pi - cut + 1e-9
    if abs(math.remainder(a, 2 * math.pi)) < min(cut, math.pi) - 1e-9:
        assert math.isclose(e, wrap(a), abs_tol=1e-9)  # small errors: the short way, as wrap


@given(st.floats(-50.0, 50.0), st.floats(0.01, 5.0), dirs)
def test_turn_error_with_symmetric_limits_is_wrap_exactly(a, u, s):
    e, w = turn_error(a, -u, u, s), wrap(a)
    assert e == w or abs(abs(e - w) - 2 * math.pi) < 1e-9  # bit for bit, but for which end of +-pi


def test_turn_error_turns_a_weak_side_error_through_the_strong_side():
    lo, hi = -0.0834, 0.2747  # 35 deg left, 12 deg right at 25 m/s; orbit CCW (the strong side)
    assert turn_error(-1.3, lo, hi, 1.0) == -1.3  # short enough: right, the weak way
    assert math.isclose(turn_error(-1.6, lo, hi, 1.0), 2 * math.pi - 1.6)  # quicker left round
    # Orbit CW (the weak side): errors against it (left) turn left only up to half a turn.
    assert math.isclose(turn_error(3.0, lo, hi, -1.0), 3.0)
    assert math.isclose(turn_error(3.3, lo, hi, -1.0), 3.3 - 2 * math.pi)


@given(headings, small)
def test_rotation_matches_libm_of_the_turned_heading(h, a):
    # Reference in extended precision so the rounding of h + a itself does not count.
    ref = np.longdouble(h) + np.longdouble(a)
    c, s = rotate_small(math.cos(h), math.sin(h), a)
    assert abs(c - np.cos(ref)) <= 3 * EPS and abs(s - np.sin(ref)) <= 3 * EPS


def test_rotation_drift_over_a_long_run_stays_at_rounding_level():
    # 12 000 stage-sized turns (a 120 s run at dt 0.01): the carried cos/sin stay on the unit
    # circle and on the summed heading to ~1e-13, far inside the kernel's 1e-9 rad budget.
    rng = np.random.default_rng(1)
    turns = rng.uniform(-0.08, 0.08, 12_000)
    h0 = rng.uniform(-math.pi, math.pi, 64)
    c, s = np.cos(h0), np.sin(h0)
    for a in turns:
        c, s = rotate_small(c, s, a)
    total = h0.astype(np.longdouble) + np.sum(turns.astype(np.longdouble))
    assert np.max(np.abs(c - np.cos(total))) < 1e-12 and np.max(np.abs(s - np.sin(total))) < 1e-12
    assert np.max(np.abs(c * c + s * s - 1.0)) < 1e-12


@given(headings, headings, st.floats(-500, 500), st.floats(-500, 500))
def test_seam_follower_is_the_bearing_only_law(gi, gj, xj, yj):
    x, y = 3.0, -7.0
    if math.hypot(xj - x, yj - y) < 1e-3:
        return
    d = turn_demand(False, 0.0, x, y, gi, math.cos(gi), math.sin(gi), 20.0, xj, yj, gj, 1.3, 0.8, 0, 0, 1, 1, -1, 1)
    los = math.atan2(yj - y, xj - x)
    assert math.isclose(d, follower_demand(gi, gj, los, 1.3, 0.8), rel_tol=1e-12, abs_tol=1e-12)


@given(headings, st.floats(-300, 300), st.floats(-300, 300))
def test_seam_leader_dispatches_its_phase(g, x, y):
    c, s = math.cos(g), math.sin(g)
    args = (x, y, g, c, s, 28.0, x + 1, y + 1, g)
    target, limits = (5.0, -2.0, 80.0, -1.0), (-0.4, 0.9)
    join = turn_demand(True, PHASE_JOIN, *args, 0.0, 0.0, *target, *limits)
    hold = turn_demand(True, PHASE_HOLD, *args, 0.0, 0.0, *target, *limits)
    approach = turn_demand(True, PHASE_APPROACH, *args, 0.0, 0.0, *target, *limits)
    assert math.isclose(join, cc_arc_turn_rate(x, y, g, 28.0, *target), rel_tol=1e-12, abs_tol=1e-12)
    assert hold == approach == orbit_hold_turn_rate(x, y, g, 28.0, *target, *limits)


def test_seam_is_elementwise_per_role():
    rng = np.random.default_rng(4)
    n = 50
    g, gj = rng.uniform(-4, 4, n), rng.uniform(-4, 4, n)
    x, y, xj, yj = (rng.uniform(-100, 100, n) for _ in range(4))
    phase = rng.choice([PHASE_JOIN, PHASE_HOLD, PHASE_APPROACH], n)
    for leader in (True, False):
        fixed = (1.0, 0.9, 0.0, 0.0, 40.0, 1.0, -0.3, 0.8)
        vec = turn_demand(leader, phase, x, y, g, np.cos(g), np.sin(g), 25.0, xj, yj, gj, *fixed)
        one = [
            turn_demand(leader, *a, 25.0, b, c, d, *fixed)
            for a, b, c, d in zip(zip(phase, x, y, g, np.cos(g), np.sin(g)), xj, yj, gj)
        ]
        assert np.allclose(vec, one, rtol=1e-14, atol=1e-14)
