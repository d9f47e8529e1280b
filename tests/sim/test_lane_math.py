"""The lanes kernel's inline trig (mission.sim.lane_math) against numpy's libm, over the ranges
the guidance feeds it, and compiled by numba to the same values."""

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mission.guidance import demand, wind
from mission.sim import lane_math as lm


def _ulps(got, want):
    return np.max(np.abs(got - want) / np.spacing(np.maximum(np.abs(want), 1e-300)))


def test_arctan_and_arctan2_within_a_few_ulp_with_numpys_quadrants():
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.normal(0, 1, 50_000), rng.normal(0, 1e3, 5_000), rng.normal(0, 1e-3, 5_000)])
    y = np.concatenate([rng.normal(0, 1, 50_000), rng.normal(0, 1e-3, 5_000), rng.normal(0, 1e3, 5_000)])
    assert _ulps(lm.arctan(x), np.arctan(x)) <= 6
    assert _ulps(lm.arctan2(y, x), np.arctan2(y, x)) <= 6
    zx = np.array([0.0, -0.0, 0.0, -0.0, 1.0, -1.0, 0.0, np.inf, -np.inf])
    zy = np.array([0.0, 0.0, -0.0, -0.0, 0.0, 0.0, 1.0, 1.0, -1.0])
    with np.errstate(divide="ignore", invalid="ignore"):
        assert np.array_equal(lm.arctan2(zy, zx), np.arctan2(zy, zx))  # signed zeros and the axes


def test_sin_cos_mod_hypot():
    rng = np.random.default_rng(1)
    a = rng.uniform(-2 * np.pi, 2 * np.pi, 50_000)
    assert np.max(np.abs(lm.sin(a) - np.sin(a))) <= 2.3e-16 and np.max(np.abs(lm.cos(a) - np.cos(a))) <= 2.3e-16
    e = rng.uniform(-np.pi, np.pi, 50_000)
    assert np.array_equal(lm.mod(e, 2 * np.pi), np.mod(e, 2 * np.pi))  # exact where |a| < |b|
    x, y = rng.normal(0, 300, 50_000), rng.normal(0, 300, 50_000)
    assert _ulps(lm.hypot(x, y), np.hypot(x, y)) <= 1


_JIT = {}


def _compiled(name):
    if name not in _JIT:
        f = getattr(lm.LANE_NP, name)
        jit = numba.njit(error_model="numpy")  # as the kernels: 1/0 is inf (arctan(0) takes 1/|x|)
        _JIT[name] = jit(lambda a, b: f(a, b)) if name in ("arctan2", "mod") else jit(lambda a: f(a))
    return _JIT[name]


@pytest.mark.filterwarnings("ignore:divide by zero:RuntimeWarning", "ignore:overflow:RuntimeWarning")  # arctan(0)
@settings(max_examples=60, deadline=None)
@given(y=st.floats(-1e6, 1e6), x=st.floats(-1e6, 1e6))
def test_numba_compiles_the_same_functions(y, x):
    # No FMA contraction here: the compiled value is numpy's to the bit.
    assert _compiled("arctan2")(y, x) == pytest.approx(float(lm.arctan2(np.array([y]), np.array([x]))[0]), abs=0)
    assert _compiled("arctan")(x) == float(lm.arctan(np.array([x]))[0])
    if abs(x) < 1e5:
        assert _compiled("sin")(x) == float(lm.sin(np.array([x]))[0])


_LANE_WIND_STEP = []


def _lane_wind_step():
    """The lanes kernel's wind step (the guidance source with ``np`` rebound), jitted as the
    kernel's: the course hold (``course_error``, ``course_hold``) comes with it."""
    if not _LANE_WIND_STEP:
        f = lm.lanes_compile(demand.wind_step)
        # Thirteen named arguments (numba does not compile a ``*args`` lambda).
        _LANE_WIND_STEP.append(
            numba.njit(error_model="numpy")(
                lambda m, vt, vg, u, e, c, s, wx, wy, a0, a1, l0, l1: f(m, vt, vg, u, e, c, s, wx, wy, a0, a1, l0, l1)
            )
        )
    return _LANE_WIND_STEP[0]


@settings(max_examples=60, deadline=None)
@given(
    mode=st.sampled_from([wind.MODE_GROUND, wind.MODE_AIR]),
    v=st.floats(12, 40),
    dv=st.floats(-3, 3),
    ratio=st.floats(0, 0.3),
    wind_dir=st.floats(-np.pi, np.pi),
    chi=st.floats(-np.pi, np.pi),
    u=st.floats(-0.1, 0.1),
    error=st.floats(-0.3, 0.3),
)
def test_the_lanes_wind_step_has_the_course_hold(mode, v, dv, ratio, wind_dir, chi, u, error):
    # The same five outputs as the numpy seam for a non-zero course error, and the error matters
    # in ground mode exactly as course_hold says (a lanes clone missing it would fly u).
    wx, wy = ratio * v * np.cos(wind_dir), ratio * v * np.sin(wind_dir)
    args = (mode, v, v + dv, u, error, np.cos(chi), np.sin(chi), wx, wy, 0.5 * v, 2.0 * v, -20.0, 20.0)
    got = _lane_wind_step()(*args)
    want = demand.wind_step(*args)
    for g, w in zip(got, want):
        assert g == pytest.approx(float(w), rel=1e-12, abs=1e-12)
    plain = demand.wind_step(*args[:4], 0.0, *args[5:])
    if mode == wind.MODE_GROUND and abs(error) > 1e-3 and plain[4] == 0.0 and want[4] == 0.0:
        assert got[0] == pytest.approx(plain[0] - wind.COURSE_HOLD_GAIN * error, rel=1e-9, abs=1e-12)
