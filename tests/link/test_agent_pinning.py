"""The agent's link pins its vehicle (docs/guides/safety.md): frames claiming to be the vehicle from any other
address are ignored and counted, and never move the agent's idea of where it is."""

import math
import socket

import pytest

from mission.link import DuplicateSystemId
from tests.waiting import wait_for
from vehicles.mavlink_io import new_codec
from vehicles.mavlink_profile import MODES
from vehicles.mavlink_profile import mavlink as M

from .conftest import ORIGIN, port_of

# a vehicle endpoint and a link over real UDP sockets on loopback, on the wall clock
pytestmark = pytest.mark.integration

FAR_EAST_M = 10_000.0


def pack(codec, msg) -> bytes:
    buf = msg.pack(codec)
    codec.seq = (codec.seq + 1) % 256
    return bytes(buf)


@pytest.fixture
def spoofer(link):
    """A socket on another port that speaks as system 7, component 1 (the vehicle's identity)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    codec = new_codec(7, 1)
    target = ("127.0.0.1", link.local_address[1])
    yield lambda msg: sock.sendto(pack(codec, msg), target)
    sock.close()


def spoofed_position(t_ms: int):
    lat, lon, alt = ORIGIN.to_geodetic(FAR_EAST_M, 0.0, 100.0)
    return M.MAVLink_global_position_int_message(
        t_ms, int(lat * 1e7), int(lon * 1e7), int(alt * 1000), 100_000, 0, 0, 0, 9000
    )


def test_spoofed_telemetry_from_another_port_does_not_move_the_agent(vehicle, link, spoofer):
    before = link.wait_state()
    pinned = link.pinned_address
    assert pinned == ("127.0.0.1", port_of(vehicle))
    # Stamped far ahead of the vehicle's clock, so a link that took them would keep them as latest.
    for k in range(20):
        spoofer(spoofed_position(int(before.time_s * 1000) + 60_000 + k))
        spoofer(
            M.MAVLink_heartbeat_message(M.MAV_TYPE_FIXED_WING, M.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, MODES["RTL"], 4, 3)
        )
    wait_for(lambda: link.counters.get("foreign_source", 0) >= 40, 5.0, "40 foreign-source frames counted")
    # Several genuine samples after the spoof: every one is where the vehicle really is.
    t = before.time_s
    for _ in range(5):
        st = link.wait_state(newer_than_s=t, timeout_s=2.0)
        t = st.time_s
        assert math.hypot(*st.position_xy_m) < 1_000.0, st.position_enu_m
        assert st.time_s < before.time_s + 30.0
        assert st.mode != "RTL"
    assert link.pinned_address == pinned
    assert sum(link.ignored_sources.values()) >= 40 and pinned not in link.ignored_sources
    link.check()  # after connect, a spoofer is not a reason to give up the vehicle


def test_spoofed_ack_does_not_confirm_a_command(vehicle, link, spoofer):
    # The vehicle refuses GUIDED_CHANGE_SPEED outside GUIDED; a forged ACCEPTED from elsewhere
    # must not turn that into a success.
    for _ in range(5):
        spoofer(M.MAVLink_command_ack_message(43000, M.MAV_RESULT_ACCEPTED))
    wait_for(lambda: link.counters.get("foreign_source", 0) >= 5, 5.0, "5 foreign-source frames counted")
    with pytest.raises(Exception, match="rejected"):
        link.set_airspeed(20.0)


def test_an_impostor_heard_while_connecting_still_makes_connect_refuse(vehicle, link_factory):
    fresh = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}").open()
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    codec = new_codec(7, 1)
    try:
        for _ in range(3):
            hb = M.MAVLink_heartbeat_message(M.MAV_TYPE_FIXED_WING, M.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 3, 3)
            sock.sendto(pack(codec, hb), ("127.0.0.1", fresh.local_address[1]))
        with pytest.raises(DuplicateSystemId):
            fresh.connect(timeout_s=5.0)
    finally:
        sock.close()
