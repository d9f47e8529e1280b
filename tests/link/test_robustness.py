"""Bad input never crashes the vehicle: garbage, bad CRC, other systems, unsigned, duplicate ids."""

import math
import socket
import time

import pytest

from mission.errors import LinkLost, LinkTimeout
from mission.link import DuplicateSystemId
from tests.waiting import wait_for
from vehicles.mavlink_io import new_codec, signing_key
from vehicles.mavlink_profile import mavlink as M

from .conftest import BACKENDS, bank_limits_rad, port_of

# a vehicle endpoint and a link over real UDP sockets on loopback, on the wall clock
pytestmark = pytest.mark.integration

KEY = signing_key("circumnav test key")


@pytest.fixture
def raw(vehicle):
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    target = ("127.0.0.1", port_of(vehicle))
    codec = new_codec(250, 190)
    yield lambda data: sock.sendto(data, target), codec
    sock.close()


def pack(codec, msg) -> bytes:
    buf = msg.pack(codec)
    codec.seq = (codec.seq + 1) % 256
    return bytes(buf)


@pytest.mark.parametrize("backend", BACKENDS)
def test_garbage_and_bad_crc_are_counted_and_the_vehicle_keeps_serving(vehicle, link, raw):
    send, codec = raw
    send(b"\x00hello, not mavlink" * 5)
    send(b"\xfd\x30\x00")  # a v2 header that promises more than it brings
    frame = bytearray(
        pack(codec, M.MAVLink_command_long_message(7, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0))
    )
    frame[12] ^= 0xFF  # corrupt the payload: CRC no longer matches
    send(bytes(frame))
    stats = vehicle.stats()
    wait_for(
        lambda: vehicle.stats()["link0_bad_crc"] >= 1 and vehicle.stats()["link0_garbage"] >= 2,
        3.0,
        "a bad CRC and two garbage frames counted",
    )
    assert not vehicle.armed  # the corrupted ARM did nothing
    link.arm()  # and real commands still work
    assert vehicle.armed
    assert stats is not None


@pytest.mark.parametrize("backend", BACKENDS)
def test_commands_for_another_system_are_ignored_and_counted(vehicle, link, raw):
    send, codec = raw
    send(pack(codec, M.MAVLink_command_long_message(99, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)))
    send(pack(codec, M.MAVLink_command_long_message(7, 42, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)))
    wait_for(lambda: vehicle.stats()["link0_other_system"] >= 2, 3.0, "two frames for another system counted")
    assert not vehicle.armed


@pytest.mark.parametrize("backend", BACKENDS)
def test_second_autopilot_with_our_id_is_refused_by_the_vehicle(vehicle, link, raw):
    send, _ = raw
    impostor = new_codec(7, 1)
    send(pack(impostor, M.MAVLink_heartbeat_message(M.MAV_TYPE_FIXED_WING, M.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 0, 3)))
    assert "Duplicate SYSID 7" in link.wait_statustext("Duplicate SYSID")
    send(pack(impostor, M.MAVLink_command_long_message(7, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)))
    wait_for(lambda: vehicle.stats()["link0_duplicate_system"] >= 2, 3.0, "two duplicate-system frames counted")
    assert not vehicle.armed


@pytest.mark.parametrize("backend", BACKENDS)
def test_two_vehicles_with_one_id_make_the_link_refuse(vehicle_factory, link_factory):
    link = link_factory("udpin:127.0.0.1:0").open()
    port = link.local_address[1]
    vehicle_factory(urls=[f"udpout:127.0.0.1:{port}"])
    vehicle_factory(urls=[f"udpout:127.0.0.1:{port}"])
    with pytest.raises(DuplicateSystemId, match="two autopilots answer as system 7"):
        link.connect(timeout_s=5.0)


@pytest.mark.parametrize("backend", BACKENDS)
def test_signed_vehicle_ignores_unsigned_setpoints_and_obeys_signed_ones(vehicle_factory, link_factory, speed):
    vehicle = vehicle_factory(signing_key=KEY)
    url = f"udpout:127.0.0.1:{port_of(vehicle)}"
    unsigned = link_factory(url)
    unsigned.connect(5.0)  # telemetry is readable without the key
    with pytest.raises(LinkTimeout):
        unsigned.set_mode("GUIDED", timeout_s=1.0)
    signed = link_factory(url, signing_key=KEY, source_component=191)
    signed.connect(5.0)
    signed.prepare_guided(speed, 100.0)
    for _ in range(5):
        unsigned.send_bank(math.radians(-30))
    wait_for(lambda: vehicle.counters["unsigned_setpoints"] >= 5, 3.0, "five unsigned setpoints counted")
    assert vehicle.counters["setpoints_applied"] == 0
    signed.send_bank(math.radians(-30))
    wait_for(lambda: vehicle.counters["setpoints_applied"] == 1, 3.0, "the signed setpoint applied")


@pytest.mark.parametrize("backend", BACKENDS)
def test_wrong_key_is_rejected_like_no_key(vehicle_factory, link_factory):
    vehicle = vehicle_factory(signing_key=KEY)
    wrong = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}", signing_key=signing_key("another key"))
    with pytest.raises(LinkTimeout, match="signature check"):
        wrong.connect(1.5)  # the vehicle's signed frames fail our check
    assert vehicle.stats()["link0_bad_signature"] > 0  # and our heartbeats fail its check


def test_two_links_at_once_agent_and_ground_station(vehicle_factory, link_factory, speed):
    vehicle = vehicle_factory(urls=["udpin:127.0.0.1:0", "udpin:127.0.0.1:0"])
    agent = link_factory(f"udpout:127.0.0.1:{port_of(vehicle, 0)}")
    gcs = link_factory(f"udpout:127.0.0.1:{port_of(vehicle, 1)}", source_system=255, source_component=190)
    agent.connect(5.0)
    gcs.connect(5.0)
    agent.prepare_guided(speed, 100.0)
    assert gcs.wait_heartbeat(lambda hb: hb.custom_mode == 15).custom_mode == 15
    gcs.set_mode("LOITER")  # the operator takes over
    assert agent.wait_heartbeat(lambda hb: hb.custom_mode == 12).custom_mode == 12
    a, g = agent.wait_state(), gcs.wait_state()
    assert math.dist(a.position_enu_m, g.position_enu_m) < speed * 0.5


def test_link_loss_is_reported_after_three_seconds_without_heartbeat(vehicle, link):
    link.check()
    vehicle.stop()
    started = time.monotonic()
    while not link.link_lost:
        assert time.monotonic() - started < 6.0
        time.sleep(0.05)
    with pytest.raises(LinkLost, match="no heartbeat"):
        link.check()
    assert time.monotonic() - started >= 2.0  # 3 s after the last heartbeat, which came < 1 s before stop


@pytest.mark.parametrize("backend", BACKENDS)
def test_parameters_list_read_set_and_refuse(vehicle, link):
    params = link.list_params()
    assert params["SYSID_THISMAV"] == 7
    assert params["CN_ROLL_LFT_DEG"] == pytest.approx(35.0)
    assert params["CN_ROLL_RGT_DEG"] == pytest.approx(12.0)
    assert {"AIRSPEED_CRUISE", "WP_LOITER_RAD", "SR0_POSITION"} <= set(params)
    assert link.set_param("CN_ROLL_RGT_DEG", 10.0) == pytest.approx(10.0)  # tightening the damaged side: yes
    assert bank_limits_rad(vehicle)[1] == pytest.approx(math.radians(10.0))
    assert link.set_param("CN_ROLL_RGT_DEG", 20.0) == pytest.approx(10.0)  # beyond the physical 12: refused
    assert link.set_param("CN_ROLL_RGT_DEG", 95.0) == pytest.approx(10.0)  # refused, old value back
    assert bank_limits_rad(vehicle)[1] == pytest.approx(math.radians(10.0))
    assert link.set_param("SYSID_THISMAV", 9) == 7
    assert link.get_param("WP_LOITER_RAD") == pytest.approx(60.0)
