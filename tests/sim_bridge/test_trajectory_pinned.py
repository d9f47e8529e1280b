"""Pins a short JSBSimBackend trajectory to a recording, so that speed work on the per-tick
path cannot change what the loops do (same laws, gains, rates; outputs equal to rounding).

Re-record only for an intended behaviour change: ``python -m tests.sim_bridge.test_trajectory_pinned``.
"""

import json
import math
from pathlib import Path

import pytest

from sim_bridge.backend import JSBSimBackend

from .conftest import ORIGIN_ALT_M, initial

RECORDING = Path(__file__).with_name("data") / "trajectory_pinned.json"


def trajectory() -> list[dict]:
    """Bank, turn-rate, altitude, airspeed and bank-limit commands in uneven steps, with states."""
    b = JSBSimBackend(initial(yaw_rad=0.3))
    out = []

    def fly(seconds, dt_s):
        for _ in range(int(round(seconds / dt_s))):
            b.step(dt_s)
            out.append({k: getattr(b.state(), k) for k in b.state().__struct_fields__})

    fly(1.0, 0.05)
    b.command_bank(math.radians(-25.0))
    fly(4.0, 0.03)
    b.command_turn_rate(0.12)
    fly(4.0, 0.05)
    b.command_altitude(ORIGIN_ALT_M + 120.0)
    b.command_airspeed(38.0)
    fly(4.0, 0.1)
    b.set_bank_limits(math.radians(20.0), math.radians(30.0))
    b.command_bank(math.radians(40.0))
    fly(3.0, 0.0125)
    return out[::4]  # every 4th state keeps the recording small


def test_trajectory_matches_recording():
    want = json.loads(RECORDING.read_text())
    got = trajectory()
    assert len(got) == len(want)
    for g, w in zip(got, want):
        for k, v in w.items():
            assert g[k] == pytest.approx(v, rel=1e-9, abs=1e-9), (k, g["time_s"])


if __name__ == "__main__":
    RECORDING.write_text(json.dumps(trajectory()))
