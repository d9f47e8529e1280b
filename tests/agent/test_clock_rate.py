"""The agent's measure of its vehicle clock's rate against the wall clock (mission.agent.clock_rate)."""

import numpy as np
import pytest

from mission.agent.clock_rate import MIN_BASELINE_S, REANCHOR_S, ClockRate


def feed(rate, seconds, k=3.0, start_wall=100.0, start_t=0.0, jitter_s=0.0, seed=1, period_s=0.05):
    rng = np.random.default_rng(seed)
    got = None
    for i in range(int(seconds / period_s)):
        wall = start_wall + i * period_s
        got = rate.update(start_t + k * wall - k * start_wall, wall + rng.uniform(0.0, jitter_s))
    return got


def test_no_rate_before_a_baseline_then_the_time_scale_despite_milliseconds_of_read_jitter():
    r = ClockRate()
    assert feed(r, 0.9 * MIN_BASELINE_S) is None
    r = ClockRate()
    assert feed(r, 3.0, k=3.0, jitter_s=0.015) == pytest.approx(3.0, rel=0.02)
    r = ClockRate()
    assert feed(r, 30.0, k=1.0, jitter_s=0.015) == pytest.approx(1.0, rel=0.005)


def test_a_clock_standing_still_is_not_a_baseline_and_a_clock_going_back_starts_again():
    r = ClockRate()
    for i in range(100):  # held before arming: the stamp stands while wall time passes
        assert r.update(0.0, 100.0 + 0.05 * i) is None
    assert feed(r, 2.0, k=5.0, start_wall=105.0) == pytest.approx(5.0, rel=1e-6)  # not 5 s of standing
    assert r.update(0.5, 107.1) is None  # went back: a restart; the old rate no longer holds
    assert feed(r, 2.0, k=2.0, start_wall=107.2, start_t=0.6) == pytest.approx(2.0, rel=1e-6)


def test_a_change_of_rate_is_followed_within_two_reanchor_periods():
    r = ClockRate()
    feed(r, 20.0, k=1.0)
    t_end = 20.0 - 0.05
    got = feed(r, 2.5 * REANCHOR_S, k=2.0, start_wall=120.0, start_t=t_end + 0.1)
    assert got == pytest.approx(2.0, rel=0.02)
