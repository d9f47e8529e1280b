"""The PX4 primer (mission/link/px4.py ``Px4Steering.prime``): setpoints before the control
loop's first, and for PRIME_S after it any gap longer than a primer period filled with the
loop's last bank, then nothing: a loop that stops later is lost to PX4 as it should be."""

import math
import time

import pytest

from mission.link.px4 import PRIME_HZ, PRIME_S, Px4Steering

pytestmark = pytest.mark.integration  # threads and wall-clock waits


class FakeIo:
    system_id = 7
    closed = False

    def __init__(self):
        self.sent = []

    def ms(self):
        return 0

    def send(self, msg):
        self.sent.append((time.monotonic(), msg))


class NoTelemetry:
    state = None


def roll_of(msg) -> float:
    w, x, y, z = msg.q
    return math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))


def test_the_primer_bridges_the_loops_first_second_and_then_stops():
    io = FakeIo()
    s = Px4Steering(io, NoTelemetry())
    s.prime()
    time.sleep(0.5)
    before = len(io.sent)
    assert before >= 0.5 * PRIME_HZ * 0.5 and all(roll_of(m) == 0.0 for _, m in io.sent)  # wings level
    s.send_bank(0.2)  # the loop's first setpoint, then it stalls
    time.sleep(0.6)
    bridged = [m for _, m in io.sent[before + 1 :]]
    assert len(bridged) >= 3 and all(roll_of(m) == pytest.approx(0.2, abs=1e-6) for m in bridged)
    time.sleep(PRIME_S)  # past PRIME_S after the first loop setpoint: the primer is gone
    count = len(io.sent)
    time.sleep(0.5)
    assert len(io.sent) == count and not s._primer.is_alive()
