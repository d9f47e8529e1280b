"""Dryden turbulence (vehicles.turbulence): MIL-F-8785C figures, seeded and repeatable."""

import math

import numpy as np
import pytest

from vehicles.turbulence import (
    GUST_DT_S,
    DrydenGust,
    dryden_parameters,
    gust_coefficients,
    gust_initial,
    gust_output,
    gust_step,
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
    sigma, scale = dryden_parameters(level, 100.0)
    coef = gust_coefficients(sigma, scale, airspeed, GUST_DT_S)
    rng = np.random.default_rng(seed)
    state = np.array([gust_initial(coef, rng.standard_normal(3)) for _ in range(n_streams)]).T
    out = np.empty((n_steps, 2, n_streams))
    for k in range(n_steps):
        n = rng.standard_normal((3, n_streams))
        state = np.array(gust_step(*state, *n, *coef[:9]))
        out[k] = gust_output(*state, coef[9], coef[10])
    return out, sigma, scale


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
