"""Dryden turbulence (vehicles.turbulence): MIL-F-8785C figures, seeded and repeatable, from the
counter-based noise that the engines, the kernels and the mock share."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.sim.gust_streams import gust_streams
from tests.sim.gust_streams import update_normals as _normals
from vehicles.turbulence import (
    GUST_DT_S,
    DrydenGust,
    dryden_parameters,
    gust_coefficients,
    gust_initial,
    gust_normals,
    gust_output,
    gust_step,
    log_positive,
    sincos_turns,
    stream_keys,
)

# MIL-F-8785C low altitude at h = 100 m = 328 ft, worked by hand: 0.177 + 0.000823 h = 0.4470;
# L = 328.08 / 0.4470^1.2 = 862 ft = 262.8 m; sigma = 0.1 W20 / 0.4470^0.4 with W20 = 15/30/45 kt.
FIGURES = {"light": (1.052, 262.8), "moderate": (2.103, 262.8), "severe": (3.155, 262.8)}


@pytest.mark.parametrize("level", sorted(FIGURES))
def test_parameters_are_the_milspec_figures(level):
    sigma, scale = dryden_parameters(level, 100.0)
    assert sigma == pytest.approx(FIGURES[level][0], rel=2e-3)
    assert scale == pytest.approx(FIGURES[level][1], rel=2e-3)
    assert dryden_parameters("none", 100.0)[0] == 0.0


def _streams(level, airspeed, n_streams=120, n_steps=30000, seed=4):
    """Gusts of ``n_streams`` vehicles (ids 1..n of scenario ``seed``) driven by the engines' noise."""
    sigma, scale = dryden_parameters(level, 100.0)
    coef = gust_coefficients(sigma, scale, airspeed, GUST_DT_S)
    keys = stream_keys(np.full(n_streams, seed), np.arange(1, n_streams + 1))
    return gust_streams(coef, keys, n_steps), sigma, scale


def _autocorrelation(series, lag):
    return float(np.mean(series[:-lag] * series[lag:]) / np.mean(series * series))


@pytest.mark.parametrize("level", ["light", "moderate", "severe"])
def test_standard_deviation_and_length_scale_within_ten_percent(level):
    airspeed = 20.0
    out, sigma, scale = _streams(level, airspeed)
    u, v = out[:, 0, :], out[:, 1, :]
    assert u.std() == pytest.approx(sigma, rel=0.10)
    assert v.std() == pytest.approx(sigma, rel=0.10)
    # Frozen field passed at the airspeed: a lag of k steps is k * dt * V metres.
    lag = int(round(scale / (airspeed * GUST_DT_S)))
    xi = lag * GUST_DT_S * airspeed
    l_u = -xi / math.log(_autocorrelation(u, lag))  # rho_u = exp(-xi / L)
    assert l_u == pytest.approx(scale, rel=0.10)
    rho_v = _autocorrelation(v, lag)  # rho_v = exp(-xi / L) (1 - xi / 2L): solve for L
    lo, hi = 0.3 * scale, 3.0 * scale
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if math.exp(-xi / mid) * (1 - xi / (2 * mid)) < rho_v else (lo, mid)
    assert 0.5 * (lo + hi) == pytest.approx(scale, rel=0.10)


def test_seeded_and_repeatable():
    a = [DrydenGust("moderate", 100.0, 20.0, seed=3, vehicle_id=2).step() for _ in range(1)]
    g1, g2, g3 = (DrydenGust("moderate", 100.0, 20.0, seed=s, vehicle_id=2) for s in (3, 3, 4))
    s1 = [g1.step() for _ in range(200)]
    s2 = [g2.step() for _ in range(200)]
    s3 = [g3.step() for _ in range(200)]
    assert s1 == s2 and s1 != s3 and a[0] == s1[0]
    still = DrydenGust("none", 100.0, 20.0, seed=3, vehicle_id=2)
    assert {still.step() for _ in range(10)} == {(0.0, 0.0)}


def test_the_polynomial_log_and_sincos_are_libms_to_a_few_ulp():
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.uniform(0.0, 1.0, 100_000), 2.0 ** -np.arange(0, 54), [2.0**-53 * 3]])
    x = x[x > 0]
    assert np.max(np.abs(log_positive(x) - np.log(x)) / np.maximum(np.abs(np.log(x)), 1e-300)) < 4e-16
    assert log_positive(np.ones(1))[0] == 0.0
    u = np.concatenate([rng.uniform(0.0, 1.0, 100_000), np.arange(64) / 64])
    c, s = sincos_turns(u)
    assert np.max(np.abs(c - np.cos(2 * np.pi * u))) < 1e-15 and np.max(np.abs(s - np.sin(2 * np.pi * u))) < 1e-15
    assert np.all(c * c + s * s == pytest.approx(1.0, abs=4e-16))


def _normal_cdf(x):
    return 0.5 * (1.0 + np.vectorize(math.erf)(x / math.sqrt(2.0)))


def test_gust_normals_are_independent_standard_normals():
    n = 200_000
    keys = stream_keys(np.full(n, 7), np.arange(n) % 5 + 1)
    a = _normals(keys, 3)  # five streams at one counter: the same five rows repeated
    assert np.array_equal(a[:, :5], a[:, 5:10])
    draws = _normals(stream_keys(np.arange(n), np.ones(n)), 1)  # (3, n): one per scenario seed
    later = _normals(stream_keys(np.arange(n), np.ones(n)), 2)
    for z in (*draws, *later):
        assert abs(z.mean()) < 5 / math.sqrt(n) and z.std() == pytest.approx(1.0, abs=0.01)
        # Kolmogorov-Smirnov distance to the normal CDF (the 0.1% critical value is 1.95 / sqrt n).
        zs = np.sort(z)
        assert np.max(np.abs(np.arange(1, n + 1) / n - _normal_cdf(zs))) < 1.95 / math.sqrt(n)
    pairs = [(draws[0], draws[1]), (draws[0], draws[2]), (draws[1], draws[2]), (draws[0], later[0])]
    for p, q in pairs:
        assert abs(np.corrcoef(p, q)[0, 1]) < 5 / math.sqrt(n)
    assert np.mean(draws[0] ** 4) == pytest.approx(3.0, rel=0.05)  # the tails of a normal


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**62), vid=st.integers(0, 10_000), update=st.integers(0, 10**9))
def test_the_kernels_compile_the_same_normals(seed, vid, update):
    from mission.sim.gust_noise import gust_normals as compiled

    key = stream_keys(seed, vid)
    want = [float(v[0]) for v in gust_normals(key, np.full(1, update, dtype=np.uint64))]
    assert list(_jit_normals(compiled)(key[0], np.uint64(update))) == want  # bit for bit: no FMA here


_JITTED = {}


def _jit_normals(compiled):
    import numba

    if "f" not in _JITTED:
        _JITTED["f"] = numba.njit(lambda k, c: compiled(k, c))
    return _JITTED["f"]


def test_the_mock_meets_the_batch_engines_gusts():
    from mission.sim.wind_setup import update_normals

    sigma, scale = dryden_parameters("moderate", 100.0)
    coef = gust_coefficients(sigma, scale, 20.0, GUST_DT_S)
    mock = DrydenGust("moderate", 100.0, 20.0, seed=9, vehicle_id=4)
    key = stream_keys(9, 4)
    state = gust_initial(coef, update_normals(key, 0)[0])
    assert np.array_equal(mock.state, state)
    for k in range(1, 50):
        ug, vg = mock.step()
        state = np.array(gust_step(*state, *update_normals(key, k)[0], *coef[:9]))
        assert (ug, vg) == tuple(float(v) for v in gust_output(*state, coef[9], coef[10]))
