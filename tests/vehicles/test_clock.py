"""ScaledClock: K x wall, slip, and pause/resume (hold until armed)."""

import math

import pytest

from vehicles.clock import ScaledClock
from vehicles.errors import VehicleConfigError


class FakeWall:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def test_scaled_clock_runs_k_times_the_wall_and_slips():
    wall = FakeWall()
    clock = ScaledClock(4.0, wall=wall)
    wall.t += 2.0
    assert clock.now_s() == pytest.approx(8.0)
    clock.slip(3.0)
    assert clock.now_s() == pytest.approx(5.0)
    assert clock.wall_delay_s(9.0) == pytest.approx(1.0)


def test_paused_clock_stands_still_and_resumes_without_a_jump():
    wall = FakeWall()
    clock = ScaledClock(4.0, wall=wall, paused=True)
    wall.t += 10.0
    clock.restart()  # restarting a paused clock keeps it paused at zero
    wall.t += 5.0
    assert clock.paused and clock.now_s() == 0.0
    assert clock.wall_delay_s(1.0) == math.inf
    assert clock.wall_delay_s(0.0) == 0.0
    clock.resume()
    assert clock.now_s() == 0.0
    wall.t += 1.0
    assert clock.now_s() == pytest.approx(4.0)
    clock.pause()
    wall.t += 7.0
    assert clock.now_s() == pytest.approx(4.0)
    clock.resume()
    wall.t += 0.5
    assert clock.now_s() == pytest.approx(6.0)


def test_time_scale_must_be_positive():
    with pytest.raises(VehicleConfigError, match="time_scale must be > 0"):
        ScaledClock(0.0)
