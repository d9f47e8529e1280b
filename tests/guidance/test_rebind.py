"""The guidance on plain floats (``rebind.scalar``) gives what the numpy original gives.

The agent steers with scalar clones of the guidance functions (the same code objects, ``np``
bound to a math-based stand-in). They must agree with numpy: exactly for the arithmetic and the
comparisons (NaN, inf and -0.0 included), within a few ulps where math's and numpy's libm
round a transcendental function differently, whatever the inputs.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mission.guidance.demand import turn_demand
from mission.guidance.leader import leader_next_phase_unit
from mission.guidance.rebind import SCALAR_NP, scalar
from vehicles.limits import bank_from_turn_rate, saturate, turn_rate_from_bank, wrap

SPECIAL = [0.0, -0.0, 1.0, -1.0, 0.5, -2.5, 1e-300, -1e-300, 1e300, -1e300, math.pi, math.inf, -math.inf, math.nan]
ULPS = 4  # math vs numpy libm, one transcendental after another


def close(a, b, ulps=ULPS) -> bool:
    a, b = float(a), float(b)
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if math.isinf(a) or math.isinf(b) or ulps == 0:
        return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)
    return abs(a - b) <= ulps * np.spacing(max(abs(a), abs(b)))


EXACT_1 = ["abs", "sqrt", "floor", "sign", "isfinite", "radians", "degrees"]
EXACT_2 = ["maximum", "minimum", "mod", "copysign", "logical_and", "logical_or"]
LIBM_1 = ["cos", "sin", "tan", "arctan"]


@pytest.mark.parametrize("name", EXACT_1 + LIBM_1)
def test_one_argument_stand_ins_match_numpy_on_the_special_values(name):
    with np.errstate(all="ignore"):
        for x in SPECIAL:
            got, want = getattr(SCALAR_NP, name)(x), getattr(np, name)(x)
            assert close(got, want, 0 if name in EXACT_1 else ULPS), (name, x, got, want)


@pytest.mark.parametrize("name", EXACT_2 + ["arctan2", "hypot"])
def test_two_argument_stand_ins_match_numpy_on_the_special_values(name):
    with np.errstate(all="ignore"):
        for x in SPECIAL:
            for y in SPECIAL:
                got, want = getattr(SCALAR_NP, name)(x, y), getattr(np, name)(x, y)
                assert close(got, want, 0 if name in EXACT_2 else ULPS), (name, x, y, got, want)


@settings(max_examples=300, deadline=None)
@given(x=st.floats(), y=st.floats())
def test_stand_ins_match_numpy_on_any_floats(x, y):
    with np.errstate(all="ignore"):
        for name in EXACT_1 + LIBM_1:
            assert close(getattr(SCALAR_NP, name)(x), getattr(np, name)(x), 0 if name in EXACT_1 else ULPS), name
        for name in EXACT_2 + ["arctan2", "hypot"]:
            got, want = getattr(SCALAR_NP, name)(x, y), getattr(np, name)(x, y)
            assert close(got, want, 0 if name in EXACT_2 else ULPS), (name, got, want)


def test_a_numpy_function_without_a_stand_in_is_a_clear_error():
    with pytest.raises(AttributeError, match="numpy.linalg has no scalar stand-in"):
        SCALAR_NP.linalg  # noqa: B018


def test_a_scalar_clone_shares_the_numpy_functions_code():
    assert scalar(turn_demand).__code__ is turn_demand.__code__
    assert scalar(turn_demand) is scalar(turn_demand)  # built once
    assert scalar(turn_demand).__globals__["np"] is SCALAR_NP


angles = st.floats(-10.0, 10.0)
coords = st.floats(-5000.0, 5000.0)


@settings(max_examples=400, deadline=None)
@given(
    x=coords, y=coords, gamma=angles, speed=st.floats(5.0, 60.0), xj=coords, yj=coords, gamma_j=angles,
    c1=st.floats(0.0, 5.0), c2=st.floats(0.0, 5.0),
)  # fmt: skip
def test_the_follower_demand_on_floats_is_the_numpy_demand(x, y, gamma, speed, xj, yj, gamma_j, c1, c2):
    args = (False, 0.0, x, y, gamma, math.cos(gamma), math.sin(gamma), speed, xj, yj, gamma_j, c1, c2,
            0.0, 0.0, 1.0, 1.0, -1.0, 1.0)  # fmt: skip
    assert close(scalar(turn_demand)(*args), turn_demand(*args), 64)


@settings(max_examples=400, deadline=None)
@given(
    phase=st.sampled_from([0.0, 1.0, 2.0]), x=coords, y=coords, gamma=angles, speed=st.floats(5.0, 60.0),
    tx=coords, ty=coords, radius=st.floats(20.0, 2000.0), direction=st.sampled_from([-1.0, 1.0]),
    u_min=st.floats(-1.0, -0.01), u_max=st.floats(0.01, 1.0),
)  # fmt: skip
def test_the_leader_demand_and_phase_on_floats_are_the_numpy_ones(
    phase, x, y, gamma, speed, tx, ty, radius, direction, u_min, u_max
):
    c, s = math.cos(gamma), math.sin(gamma)
    with np.errstate(all="ignore"):
        args = (phase, x, y, gamma, c, s, speed, tx, ty, radius, direction, u_min, u_max)
        assert scalar(leader_next_phase_unit)(*args) == leader_next_phase_unit(*args)
        args = (True, phase, x, y, gamma, c, s, speed, x, y, gamma, 1.0, 2.0, tx, ty, radius, direction, u_min, u_max)
        got, want = scalar(turn_demand)(*args), turn_demand(*args)
    # A leader's demand is a blend of a few laws, each a chain of libm calls: a relative bound.
    assert close(got, want, 64) or abs(got - want) <= 1e-12 * max(1.0, abs(want)), (got, want)


@given(u=st.floats(), lo=st.floats(-2.0, -0.01), hi=st.floats(0.01, 2.0), speed=st.floats(1.0, 100.0))
def test_limits_on_floats_are_the_numpy_ones(u, lo, hi, speed):
    with np.errstate(all="ignore"):
        assert close(scalar(saturate)(u, lo, hi), saturate(u, lo, hi), 0)
        assert close(scalar(bank_from_turn_rate)(u, speed), bank_from_turn_rate(u, speed))
        assert close(scalar(turn_rate_from_bank)(u, speed), turn_rate_from_bank(u, speed))
        assert close(scalar(wrap)(u), wrap(u), 0)
