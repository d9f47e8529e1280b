"""The agent's link refuses what is not its aircraft: another system id, a vehicle that is not a
fixed-wing, or no autopilot at all, each in one clear line (docs/reference/mavlink.md, docs/guides/safety.md)."""

import socket

import pytest

from mission.errors import LinkTimeout
from mission.link import WrongVehicle
from vehicles.mavlink_io import new_codec
from vehicles.mavlink_profile import mavlink as M

from .conftest import port_of

# a vehicle endpoint and a link over real UDP sockets on loopback, on the wall clock
pytestmark = pytest.mark.integration


def announce(link, mav_type, autopilot, system_id=7):
    """Heartbeats as ``system_id``/1 into a udpin link from a socket of our own."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    codec = new_codec(system_id, 1)
    try:
        for _ in range(3):
            hb = M.MAVLink_heartbeat_message(mav_type, autopilot, 0, 0, M.MAV_STATE_ACTIVE, 3)
            buf = hb.pack(codec)
            codec.seq = (codec.seq + 1) % 256
            sock.sendto(bytes(buf), ("127.0.0.1", link.local_address[1]))
    finally:
        sock.close()


def test_wrong_system_id_is_a_clear_error(vehicle, link_factory):
    link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}", system_id=9)
    with pytest.raises(LinkTimeout) as info:
        link.connect(timeout_s=2.0)
    assert "no heartbeat from system 9" in str(info.value) and "heard systems [7]" in str(info.value)


@pytest.mark.parametrize(
    "mav_type, autopilot, fragment",
    [
        (M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_ARDUPILOTMEGA, "not a fixed-wing"),
        (M.MAV_TYPE_FIXED_WING, M.MAV_AUTOPILOT_INVALID, "not an autopilot"),
    ],
)
def test_not_a_fixed_wing_autopilot_is_refused(link_factory, mav_type, autopilot, fragment):
    link = link_factory("udpin:127.0.0.1:0").open()
    announce(link, mav_type, autopilot)
    with pytest.raises(WrongVehicle, match=fragment):
        link.connect(timeout_s=3.0)
