"""The agent <-> vehicle profile over a paced serial link (pty pair + relay), unplug and replug.

The relay forwards at most baud/10 bytes per second each way (a pty ignores the baud, so the
pacing is ours) and counts what it forwards: that count is the bandwidth measurement.
Vehicles run at time scale 1 here: stream rates are per simulated second, so a faster clock
would multiply the bytes per wall second and the bandwidth figure would mean nothing.
"""

import math
import time

import numpy as np
import pytest

from mission.errors import LinkTimeout
from mission.link import MavlinkVehicleLink
from tests.link.conftest import ORIGIN, start_vehicle
from tests.vehicles.vehicle_process import vehicle_process
from vehicles.limits import G_MPS2
from vehicles.mavlink_io import signing_key
from vehicles.mavlink_profile import mavlink as M
from vehicles.transport.budget import HEADROOM, agent_stream_rates

pytestmark = pytest.mark.integration
SPEED = 20.0  # the mock's airspeed in tests/link
CONTROL_HZ = 20.0
KEY = signing_key("serial test passphrase")


def steer(link, seconds, bank_rad):
    """Bank setpoints at the control rate (paced by the wall clock) for ``seconds``; the states seen."""
    states = [link.wait_state()]
    next_send = time.monotonic()
    end = next_send + seconds
    while time.monotonic() < end:
        link.send_bank(bank_rad)
        next_send += 1.0 / CONTROL_HZ
        state = link.state()
        if state is not None and state.time_s > states[-1].time_s:
            states.append(state)
        time.sleep(max(0.0, next_send - time.monotonic()))
    return states


@pytest.mark.parametrize("baud, signed", [(57600, False), (921600, True)])
def test_full_profile_over_serial(relay_factory, baud, signed):
    relay = relay_factory(baud)
    key = KEY if signed else None
    vehicle = start_vehicle(system_id=7, urls=[relay.url("vehicle")], time_scale=1.0, signing_key=key)
    link = MavlinkVehicleLink(relay.url("agent", form="comma"), 7, ORIGIN, signing_key=key)
    try:
        info = link.connect(timeout_s=10.0)
        assert info.system_id == 7 and info.address == f"{relay.path('agent')}:{baud}"
        # what `mission start` asks for (its SYS_STATUS at 1 Hz included)
        rates, planned = agent_stream_rates(
            relay.url("agent"), CONTROL_HZ, signed, fixed={M.MAVLINK_MSG_ID_SYS_STATUS: 1.0}
        )
        for msgid, hz in rates.items():
            link.set_message_interval(msgid, hz)
        link.prepare_guided(SPEED, 100.0)
        assert link.wait_heartbeat(lambda hb: hb.custom_mode == 15).base_mode & 128  # GUIDED, armed

        # steering: a 20 deg left bank gives g*tan(phi)/V, measured with the vehicle's time stamps
        bank = math.radians(-20.0)
        steer(link, 1.0, bank)  # roll in
        before, t0 = relay.snapshot(), time.monotonic()
        states = steer(link, 3.0, bank)
        after, elapsed = relay.snapshot(), time.monotonic() - t0
        expected = -G_MPS2 * math.tan(bank) / SPEED
        assert np.median([s.turn_rate_radps for s in states]) == pytest.approx(expected, rel=0.03)
        assert states[-1].mode == "GUIDED"

        # bandwidth: what the relay carried while the agent steered, against the 8N1 line rate
        up = (after[("agent", "vehicle")] - before[("agent", "vehicle")]) / elapsed
        down = (after[("vehicle", "agent")] - before[("vehicle", "agent")]) / elapsed
        print(
            f"\n{baud} baud{' signed' if signed else ''}: measured {down:.0f} B/s vehicle->agent, "
            f"{up:.0f} B/s agent->vehicle of {relay.rate_Bps:.0f} B/s per direction; "
            f"planned upper bound {planned.downlink_Bps:.0f} / {planned.uplink_Bps:.0f} B/s"
        )
        # (planned sizes are upper bounds; the slack is for a late stream frame a loaded vehicle catches up)
        assert down <= planned.downlink_Bps * 1.15 and up <= planned.uplink_Bps * 1.15
        assert max(down, up) <= HEADROOM * relay.rate_Bps
        assert all(d.dropped == 0 for d in relay.directions.values())  # the radio's buffer never overflowed

        # parameters
        assert link.get_param("WP_LOITER_RAD") == pytest.approx(60.0)
        assert link.set_param("WP_LOITER_RAD", 80.0) == pytest.approx(80.0)

        # setpoints stop: after 3 s the vehicle loiters and says so
        assert "loiter" in link.wait_statustext("loiter", timeout_s=8.0).lower()
        assert vehicle.loitering and vehicle.mode_name == "GUIDED"
        assert vehicle.stats()["link0_bad_crc"] == 0
    finally:
        link.close()
        vehicle.stop()


def test_agent_side_unplug_and_replug_resumes_within_2_s(relay_factory):
    relay = relay_factory(57600)
    with vehicle_process("--mavlink", relay.url("vehicle"), vehicle_id=2) as (proc, _port, line):
        assert f"on serial:{relay.path('vehicle')}:57600" in line
        link = MavlinkVehicleLink(relay.url("agent"), 2, ORIGIN)
        try:
            link.connect(timeout_s=10.0)
            link.wait_state()
            relay.unplug("agent")
            _wait(lambda: link.counters.get("device_lost") == 1, 5.0, "the link did not notice the unplug")
            last = link.state()  # everything read before the loss is handled by now
            with pytest.raises(LinkTimeout):
                link.wait_state(newer_than_s=last.time_s, timeout_s=0.5)
            # longer than the 3 s heartbeat timeout: the link waits for its device instead of giving up
            _wait(lambda: link.link_lost, 10.0, "no heartbeat timeout while unplugged")
            link.check()  # no LinkLost: the device is being waited for
            relay.replug("agent")
            back = time.monotonic()
            state = link.wait_state(newer_than_s=last.time_s, timeout_s=2.0)
            assert time.monotonic() - back < 2.0
            assert state.time_s > last.time_s
            assert link.counters["device_reopened"] == 1
            link.set_mode("GUIDED")  # commands work again too
        finally:
            link.close()


def test_vehicle_side_unplug_and_replug_resumes_within_2_s(relay_factory):
    relay = relay_factory(57600)
    with vehicle_process("--mavlink", relay.url("vehicle"), vehicle_id=2) as (proc, _port, _line):
        link = MavlinkVehicleLink(relay.url("agent"), 2, ORIGIN)
        try:
            link.connect(timeout_s=10.0)
            last = link.wait_state()
            relay.unplug("vehicle")
            assert _silent_within(link, last, 10), "telemetry kept coming with the vehicle's device gone"
            last = link.state()
            relay.replug("vehicle")
            back = time.monotonic()
            state = link.wait_state(newer_than_s=last.time_s, timeout_s=2.0)
            assert time.monotonic() - back < 2.0 and state.time_s > last.time_s
            link.set_mode("GUIDED")
        finally:
            link.close()
        proc.terminate()
        _out, err = proc.communicate(timeout=10)
    assert "serial device lost" in err and "serial device back" in err, err
    assert proc.returncode == 0


def test_wrong_baud_is_named_when_no_heartbeat_comes(relay_factory):
    relay = relay_factory(57600)
    relay.garble = True  # what a baud mismatch delivers: bytes, never a frame
    vehicle = start_vehicle(system_id=7, urls=[relay.url("vehicle")], time_scale=1.0)
    link = MavlinkVehicleLink(relay.url("agent"), 7, ORIGIN)
    try:
        with pytest.raises(LinkTimeout, match=r"bytes on .* but no MAVLink frame: wrong baud rate \(57600\?\)"):
            link.connect(timeout_s=4.0)
    finally:
        link.close()
        vehicle.stop()


def _silent_within(link, last, frames: int) -> bool:
    """True once no newer state comes for 0.5 s; frames already in the relay's queue may land first."""
    for _ in range(frames):
        try:
            last = link.wait_state(newer_than_s=last.time_s, timeout_s=0.5)
        except LinkTimeout:
            return True
    return False


def _wait(predicate, timeout_s, message):
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(message)
        time.sleep(0.02)
