"""Every command of docs/reference/mavlink.md gets the COMMAND_ACK result ArduPilot would give, whatever the physics."""

import pytest

from mission.errors import CommandRejected, LinkTimeout
from vehicles.mavlink_profile import MAV_CMD_GUIDED_CHANGE_ALTITUDE, MAV_CMD_GUIDED_CHANGE_SPEED
from vehicles.mavlink_profile import mavlink as M

from .conftest import BACKENDS, port_of

# a vehicle endpoint and a link over real UDP sockets on loopback, on the wall clock
pytestmark = pytest.mark.integration


def rejected(fn, *args, **kwargs) -> int:
    with pytest.raises(CommandRejected) as info:
        fn(*args, **kwargs)
    return info.value.result


@pytest.mark.parametrize("backend", BACKENDS)
def test_connect_reports_a_fixed_wing_ardupilot(vehicle, link_factory):
    link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}")
    info = link.connect(timeout_s=5.0)
    assert (info.system_id, info.vehicle_type, info.autopilot) == (
        7,
        M.MAV_TYPE_FIXED_WING,
        M.MAV_AUTOPILOT_ARDUPILOTMEGA,
    )
    assert link.wait_state().mode == "FBWA"


def test_connect_to_the_wrong_system_id_times_out_naming_who_was_heard(vehicle, link_factory):
    link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}", system_id=8)
    with pytest.raises(LinkTimeout, match=r"system 8 .*heard systems \[7\]"):
        link.connect(timeout_s=1.5)


@pytest.mark.parametrize("backend", BACKENDS)
def test_guided_arm_speed_altitude_are_each_accepted(link, speed):
    link.set_mode("GUIDED")
    link.wait_heartbeat(lambda hb: hb.custom_mode == 15)
    link.arm()
    link.set_airspeed(speed + 2)
    link.set_altitude(120.0)
    state = link.wait_heartbeat(lambda hb: hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
    assert state.custom_mode == 15


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("mode, number", [("LOITER", 12), ("RTL", 11), ("CIRCLE", 1), ("AUTO", 10), ("MANUAL", 0)])
def test_every_profile_mode_is_accepted_and_shown_in_the_heartbeat(link, mode, number):
    link.set_mode(mode)
    assert link.wait_heartbeat(lambda hb: hb.custom_mode == number).custom_mode == number


@pytest.mark.parametrize("backend", BACKENDS)
def test_unknown_mode_fails_and_plain_base_mode_is_denied(link):
    # ArduPilot _set_mode_common: set_mode() refused -> FAILED; no custom-mode flag -> DENIED.
    assert (
        rejected(link.command_long, M.MAV_CMD_DO_SET_MODE, (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 7))
        == M.MAV_RESULT_FAILED
    )
    assert rejected(link.command_long, M.MAV_CMD_DO_SET_MODE, (0, 15)) == M.MAV_RESULT_DENIED


def test_set_mode_message_is_acked_with_its_message_id(link):
    link._send(M.MAVLink_set_mode_message(7, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 12))
    link.wait_heartbeat(lambda hb: hb.custom_mode == 12)
    with link._cond:
        assert link._cond.wait_for(lambda: M.MAVLINK_MSG_ID_SET_MODE in link.commands._acks, timeout=2.0)
        assert link.commands._acks[M.MAVLINK_MSG_ID_SET_MODE].result == M.MAV_RESULT_ACCEPTED


@pytest.mark.parametrize("backend", BACKENDS)
def test_guided_only_commands_fail_outside_guided(link, speed):
    assert rejected(link.set_airspeed, speed) == M.MAV_RESULT_FAILED
    assert rejected(link.set_altitude, 100.0) == M.MAV_RESULT_FAILED


@pytest.mark.parametrize("backend", BACKENDS)
def test_guided_speed_and_altitude_refusals(link, speed):
    link.set_mode("GUIDED")
    assert (
        rejected(link.command_long, MAV_CMD_GUIDED_CHANGE_SPEED, (M.SPEED_TYPE_GROUNDSPEED, speed))
        == M.MAV_RESULT_DENIED
    )
    assert rejected(link.set_airspeed, 3 * speed) == M.MAV_RESULT_FAILED  # outside AIRSPEED_MIN..MAX
    assert rejected(link.set_altitude, 0.0) == M.MAV_RESULT_DENIED  # ArduPlane refuses 0 and -1
    assert (
        rejected(link.command_int, MAV_CMD_GUIDED_CHANGE_ALTITUDE, M.MAV_FRAME_BODY_FRD, z=50.0) == M.MAV_RESULT_DENIED
    )


@pytest.mark.parametrize("backend", BACKENDS)
def test_disarm_in_flight_needs_the_force_magic(link):
    link.arm()
    assert rejected(link.disarm) == M.MAV_RESULT_FAILED
    link.disarm(force=True)
    link.wait_heartbeat(lambda hb: not hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)


@pytest.mark.parametrize("backend", BACKENDS)
def test_request_message_returns_autopilot_version(link):
    version = link.request_message(M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert version.capabilities & M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    assert version.uid == 7
    assert rejected(link.command_long, M.MAV_CMD_REQUEST_MESSAGE, (99999,)) == M.MAV_RESULT_FAILED


@pytest.mark.parametrize("backend", BACKENDS)
def test_unknown_command_is_unsupported_and_unknown_stream_fails(link):
    assert rejected(link.command_long, M.MAV_CMD_DO_SET_SERVO, (5, 1500)) == M.MAV_RESULT_UNSUPPORTED
    assert rejected(link.set_message_interval, M.MAVLINK_MSG_ID_SCALED_IMU, 5.0) == M.MAV_RESULT_FAILED
