"""The trailing mean the logged traces are judged on: a full window ends every trace."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from mission.sim.summary import convergence_from_log, rate_window, trailing_mean

finite = st.floats(-1e6, 1e6, allow_nan=False)


@given(arrays(float, st.integers(1, 200), elements=finite), st.integers(1, 50))
def test_trailing_mean_is_the_mean_of_the_window_ending_at_each_sample(values, window):
    out = trailing_mean(values, window)
    assert out.shape == values.shape
    for k in (0, values.size // 2, values.size - 1):
        lo = max(0, k + 1 - window)
        assert np.isclose(out[k], values[lo : k + 1].mean(), rtol=1e-9, atol=1e-6)


def test_rate_window_spans_five_vehicle_seconds_at_20_hz():
    assert rate_window(np.arange(0.0, 10.0, 0.05)) == 100


def test_a_ripple_the_window_averages_out_converges():
    t = np.arange(0.0, 100.0, 0.05)
    rate = -0.2 * (1 + 0.03 * np.sin(2 * np.pi * t / 0.5))  # 3% ripple, far outside the 1% band raw
    radius = np.full(t.size, 100.0)
    ok, _ = convergence_from_log(t, radius, rate, 100.0, -0.2)
    assert ok
