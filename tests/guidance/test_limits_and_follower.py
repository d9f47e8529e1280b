import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from mission.guidance.angles import wrap
from mission.guidance.follower import follower_demand, follower_turn_rate
from vehicles.limits import (
    G_MPS2,
    bank_from_turn_rate,
    bank_limits_from_turn_rate,
    turn_rate_from_bank,
    turn_rate_limits_from_bank,
)

angles = st.floats(-20.0, 20.0, allow_nan=False)
speeds = st.floats(5.0, 100.0)


def test_bank_sign_convention_right_bank_turns_clockwise():
    # docs/guides/guidance.md#frames-and-units: roll + = right wing down = clockwise = negative u.
    assert turn_rate_from_bank(math.radians(30), 25.0) < 0
    assert math.isclose(turn_rate_from_bank(math.radians(-30), 25.0), G_MPS2 * math.tan(math.radians(30)) / 25.0)


@given(st.floats(-1.5, 1.5), speeds)
def test_bank_turn_rate_round_trip(phi, v):
    assert math.isclose(bank_from_turn_rate(turn_rate_from_bank(phi, v), v), phi, abs_tol=1e-9)


def test_asymmetric_bank_limits_give_asymmetric_turn_limits():
    u_min, u_max = turn_rate_limits_from_bank(35.0, 12.0, 30.0)
    assert math.isclose(u_max, G_MPS2 * math.tan(math.radians(35)) / 30.0)
    assert math.isclose(u_min, -G_MPS2 * math.tan(math.radians(12)) / 30.0)
    left, right = bank_limits_from_turn_rate(u_min, u_max, 30.0)
    assert math.isclose(left, 35.0) and math.isclose(right, 12.0)


@given(angles)
def test_wrap_range_and_identity(a):
    w = wrap(a)
    assert -math.pi <= w < math.pi
    assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9) and math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)


@given(angles, angles, angles, st.floats(0.01, 5), st.floats(0, 5), st.floats(-10, -0.01), st.floats(0.01, 10))
def test_commands_always_inside_limits(gi, gj, los, c1, c2, lo, hi):
    u = follower_turn_rate(gi, gj, los, c1, c2, lo, hi)
    assert lo <= u <= hi


@given(angles, angles, angles, angles)
def test_law_invariant_under_rotating_the_scene(gi, gj, los, rot):
    a = follower_demand(gi, gj, los, 1.0, 0.7)
    b = follower_demand(gi + rot, gj + rot, los + rot, 1.0, 0.7)
    assert math.isclose(a, b, abs_tol=1e-9)


def test_vectorised_equals_scalar():
    rng = np.random.default_rng(1)
    gi, gj, los = rng.uniform(-4, 4, (3, 50))
    vec = follower_turn_rate(gi, gj, los, 1.0, 1.0, -8.0, 4.0)
    one = [follower_turn_rate(a, b, c, 1.0, 1.0, -8.0, 4.0) for a, b, c in zip(gi, gj, los)]
    assert np.allclose(vec, one, rtol=0, atol=0)


def test_wrapped_heading_error_takes_the_short_way():
    # j heading 179 deg, i heading -179 deg: e1 is +-2 deg, not 358 deg.
    d = follower_demand(math.radians(-179), math.radians(179), math.radians(-179), 1.0, 0.0)
    assert abs(d) < math.radians(3)
