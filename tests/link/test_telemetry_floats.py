"""Telemetry floats a vehicle sends (ATTITUDE, VFR_HUD) are checked at the edge: a frame whose CRC
passed but whose angles, rates or airspeed are NaN, infinite (or a negative airspeed) is refused and
counted, and the last good one stays in use, so the guidance never steers on it."""

import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from mission.link.frames import EnuFrame
from mission.link.telemetry import Telemetry


class _Io:
    """The handlers Telemetry registers, called by the test instead of a reader thread."""

    def __init__(self):
        self.handlers = {}

    def on(self, name, fn):
        self.handlers[name] = fn


def _attitude(**over):
    fields = {**dict(roll=0.1, pitch=0.02, yaw=0.5, rollspeed=0.0, pitchspeed=0.0, yawspeed=0.05), **over}
    return M.MAVLink_attitude_message(1000, **fields)


def _position():
    return M.MAVLink_global_position_int_message(1000, 473977420, 85455940, 100000, 100000, 1500, 1000, 0, 9000)


@pytest.fixture
def telemetry():
    io = _Io()
    return io, Telemetry(io, EnuFrame(47.397742, 8.545594, 0.0))


@pytest.mark.parametrize("field", ["roll", "pitch", "yaw", "rollspeed", "pitchspeed", "yawspeed"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_non_finite_attitude_is_refused_and_the_last_good_one_kept(telemetry, field, bad):
    io, t = telemetry
    good = _attitude()
    io.handlers["ATTITUDE"](good)
    io.handlers["ATTITUDE"](_attitude(**{field: bad}))
    assert t.attitude is good and t.rejected == 1
    io.handlers["GLOBAL_POSITION_INT"](_position())
    st = t.state
    assert all(map(math.isfinite, (st.gamma_rad, st.bank_rad, st.turn_rate_radps, st.airspeed_mps)))


@pytest.mark.parametrize("bad", [math.nan, math.inf, -1.0])
def test_a_non_finite_or_negative_airspeed_is_refused(telemetry, bad):
    io, t = telemetry
    io.handlers["VFR_HUD"](M.MAVLink_vfr_hud_message(22.0, 21.0, 90, 50, 100.0, 0.0))
    io.handlers["VFR_HUD"](M.MAVLink_vfr_hud_message(bad, 21.0, 90, 50, 100.0, 0.0))
    assert t.vfr.airspeed == 22.0 and t.rejected == 1
    io.handlers["GLOBAL_POSITION_INT"](_position())
    assert t.state.airspeed_mps == 22.0
