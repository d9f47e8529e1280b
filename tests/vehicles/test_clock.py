"""ScaledClock: K x wall, slip, and pause/resume (hold until armed)."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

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


def _on_grid(clock: ScaledClock, wall: FakeWall, anchor: float, q: float) -> bool:
    """The wall instant of the clock's next multiple of q falls on anchor + m q / K."""
    k = math.floor(clock.now_s() / q) + 1
    when = wall.t + clock.wall_delay_s(k * q)
    m = (when - anchor) * clock.time_scale / q
    return abs(m - round(m)) < 1e-6


@given(
    k=st.sampled_from([1.0, 3.0, 5.0, 10.0]),
    anchor=st.floats(0.0, 1000.0),
    steps=st.lists(st.tuples(st.sampled_from(["wait", "pause", "resume", "slip"]), st.floats(0.0, 3.0)), max_size=12),
)
def test_a_clock_on_a_grid_steps_on_it_and_never_runs_ahead(k, anchor, steps):
    # Arrange: two clocks on one wall, one on the grid of a 50 Hz physics step
    q = 0.02
    wall = FakeWall()
    wall.t = anchor + 0.37  # somewhere between grid instants
    free, gridded = ScaledClock(k, wall=wall, paused=True), ScaledClock(k, wall=wall, paused=True)
    gridded.set_grid(anchor, q)
    gridded.resume()
    free.resume()
    # Act / Assert: after every operation the grid holds, and the gridded clock is behind the
    # free one by what it gave up (less than one step per operation)
    for n, (op, x) in enumerate(steps, start=1):
        if op == "wait":
            wall.t += x
        elif op == "pause":
            free.pause()
            gridded.pause()
        elif op == "resume":
            free.resume()
            gridded.resume()
        else:
            free.slip(x)
            gridded.slip(x)
        lag = free.now_s() - gridded.now_s()
        assert -1e-9 <= lag < (n + 1) * q
        if not gridded.paused:
            assert _on_grid(gridded, wall, anchor, q)


def test_a_grid_needs_a_positive_quantum():
    with pytest.raises(VehicleConfigError, match="quantum > 0"):
        ScaledClock(1.0).set_grid(0.0, 0.0)
