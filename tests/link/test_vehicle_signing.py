"""MAVLink 2 signing on the vehicle (docs/reference/mavlink.md, docs/guides/safety.md): MAVProxy's passphrase -> key,
only signed
input commands, timestamps per (link, system, component) for every port, no lock-out by forgery."""

import hashlib
import time

import pytest

from vehicles.mavlink_profile import mavlink as M
from vehicles.signing import key_from_passphrase, now_timestamp, read_key_file

from .conftest import BACKENDS, port_of
from .raw_station import RawStation

# a vehicle endpoint and a link over real UDP sockets on loopback, on the wall clock
pytestmark = pytest.mark.integration

PASSPHRASE = "correct horse battery staple"
KEY = key_from_passphrase(PASSPHRASE)
CUSTOM = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED


def set_mode(number: int):
    return M.MAVLink_set_mode_message(7, CUSTOM, number)


def mode_of(station) -> int:
    return station.wait_for(lambda m: m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 7).custom_mode


def wait_mode(station, number: int, timeout_s: float = 3.0):
    return station.wait_for(
        lambda m: m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 7 and m.custom_mode == number, timeout_s
    )


def test_the_secret_is_sha256_of_the_passphrase_as_mavproxy_makes_it(tmp_path):
    assert KEY == hashlib.sha256(PASSPHRASE.encode()).digest()
    f = tmp_path / "key"
    f.write_text("ab" * 32 + "\n")  # `mission keys` writes 64 hex digits: still a passphrase
    assert read_key_file(f) == hashlib.sha256(("ab" * 32).encode()).digest()


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_replay_from_another_port_is_refused(vehicle_factory):
    vehicle = vehicle_factory(signing_key=KEY)
    gcs = RawStation(port_of(vehicle), key=KEY)
    gcs.hello()
    loiter = gcs.send(set_mode(12))
    wait_mode(gcs, 12)
    gcs.send(set_mode(5))
    wait_mode(gcs, 5)
    replayer = RawStation(port_of(vehicle))  # a new source port, no key: it only copies bytes
    replayer.send_bytes(loiter)
    gcs.send(M.MAVLink_timesync_message(0, 1))  # a round trip: the replay has been handled by now
    gcs.wait_for(lambda m: m.get_type() == "TIMESYNC")
    assert vehicle.mode_name == "FBWA"
    assert vehicle.stats()["link0_bad_signature"] >= 1
    gcs.close()
    replayer.close()


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_forged_future_timestamp_does_not_lock_the_station_out(vehicle_factory):
    vehicle = vehicle_factory(signing_key=KEY)
    gcs = RawStation(port_of(vehicle), key=KEY)
    gcs.hello()
    forger = RawStation(port_of(vehicle), system_id=250, component_id=190, key=key_from_passphrase("guess"))
    forger.codec.signing.timestamp = now_timestamp() + 10**12  # far in the future, same stream as gcs
    forger.send(set_mode(11))
    gcs.send(set_mode(12))  # the real station, its own (present) timestamp: still accepted
    wait_mode(gcs, 12)
    assert vehicle.mode_name == "LOITER"
    gcs.close()
    forger.close()


def test_unsigned_input_commands_nothing_and_gets_heartbeats_only(vehicle_factory):
    vehicle = vehicle_factory(signing_key=KEY)
    watcher = RawStation(port_of(vehicle))
    assert watcher.hello().custom_mode == 5  # heard, although unsigned: one heartbeat per frame it sends
    watcher.send(set_mode(15))
    watcher.send(M.MAVLink_command_long_message(7, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0))
    watcher.send(M.MAVLink_param_set_message(7, 1, b"WP_LOITER_RAD", 99.0, M.MAV_PARAM_TYPE_REAL32))
    with pytest.raises(AssertionError):  # no telemetry: an unsigned source address proves nothing
        watcher.wait_for(lambda m: m.get_type() in ("GLOBAL_POSITION_INT", "COMMAND_ACK", "PARAM_VALUE"), 1.5)
    assert (vehicle.mode_name, vehicle.armed, vehicle.params["WP_LOITER_RAD"]) == ("FBWA", False, 60.0)
    assert vehicle.counters["unsigned_rejected"] >= 3
    watcher.close()


def test_mavlink1_frames_cannot_command_a_signed_vehicle(vehicle_factory):
    vehicle = vehicle_factory(signing_key=KEY)
    old = RawStation(port_of(vehicle))
    old.hello()
    v1 = M.MAVLink(None, srcSystem=250, srcComponent=190)
    v1.WIRE_PROTOCOL_VERSION = "1.0"
    rejected = vehicle.counters["unsigned_rejected"]
    old.send_bytes(bytes(set_mode(15).pack(v1, force_mavlink1=True)))
    deadline = time.monotonic() + 3.0
    while vehicle.counters["unsigned_rejected"] == rejected and time.monotonic() < deadline:
        time.sleep(0.01)
    assert vehicle.counters["unsigned_rejected"] > rejected  # taken for unsigned, and refused
    assert vehicle.mode_name == "FBWA"
    old.close()
