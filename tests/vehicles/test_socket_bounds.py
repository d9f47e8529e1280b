"""What a stranger can make a MAVLink socket keep or send: bounded, and nothing before a valid frame.

- An unsigned RADIO_STATUS (the one message a signed vehicle takes unsigned, as ArduPilot) that
  claims the vehicle's own id does not get the sender's address refused.
- Garbage from thousands of source ports leaves a bounded number of parsers and is never answered.
- A spoofed short datagram gets no telemetry; with signing on, an unsigned or wrongly signed
  frame earns one HEARTBEAT back (no position), so a forged source address reflects nothing.
- TCP clients that send no valid frame within 2 s lose their slot; a real station then connects.

Real sockets on 127.0.0.1; seeded garbage.
"""

import random
import select
import socket
import time

import pytest

from vehicles.backend import InitialState
from vehicles.endpoint import VehicleEndpoint, telemetry
from vehicles.mavlink_io import MAX_TCP_CLIENTS, Channel, new_codec, signing_key
from vehicles.mavlink_profile import mavlink as M
from vehicles.registry import make_backend
from vehicles.transport.bounds import MAX_PARSERS, MAX_UDP_DESTINATIONS, TCP_FIRST_FRAME_S

pytestmark = pytest.mark.integration

KEY = signing_key("socket bounds test")
HOME = (47.397742, 8.545594, 488.0)


def _udp() -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(0.05)
    return sock


def _frame(codec, msg) -> bytes:
    buf = bytes(msg.pack(codec))
    codec.seq = (codec.seq + 1) % 256
    return buf


def _gcs_heartbeat():
    return M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3)


def _pump(channel: Channel, seconds: float, until=lambda: False) -> None:
    """Serve ``channel`` as a vehicle's loop does (select, receive) for ``seconds`` or until ``until()``."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and not until():
        ready, _, _ = select.select(channel.sockets(), [], [], 0.02)
        for sock in ready:
            channel.receive(sock)


def _receives(sock: socket.socket, within_s: float = 0.3) -> bytes:
    """What arrives on ``sock`` within ``within_s`` (b"" if nothing)."""
    sock.settimeout(within_s)
    try:
        return sock.recv(65535)
    except (TimeoutError, BlockingIOError):
        return b""
    except (ConnectionResetError, ConnectionRefusedError):
        return b""


# --- finding 4: an unsigned RADIO_STATUS must not lock a station out ------------------------


@pytest.fixture
def signed_vehicle():
    initial = InitialState(HOME[0], HOME[1], HOME[2] + 100.0, HOME[2], 0.0, 20.0, 0.6, 0.6, (0.0, 0.0))
    endpoint = VehicleEndpoint(
        make_backend("mock", initial),
        system_id=7,
        urls=["udpin:127.0.0.1:0"],
        home=HOME,
        time_scale=4.0,
        signing_key=KEY,
        tlog_dir=None,
    ).start()
    yield endpoint
    endpoint.stop()


class _Station:
    """A ground station on one UDP address: signed frames, and whatever else it is told to send."""

    def __init__(self, port: int):
        self.sock = _udp()
        self.target = ("127.0.0.1", port)
        self.signed = new_codec(250, 190, KEY)
        self.parser = M.MAVLink(None)

    def send(self, data: bytes) -> None:
        self.sock.sendto(data, self.target)

    def wait_for(self, predicate, timeout_s=3.0):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            data = _receives(self.sock, 0.05)
            for msg in self.parser.parse_buffer(data) or []:
                if not isinstance(msg, M.MAVLink_bad_data) and predicate(msg):
                    return msg
        raise AssertionError("no such message from the vehicle")

    def mode_is(self, number: int) -> bool:
        self.send(_frame(self.signed, _gcs_heartbeat()))
        self.wait_for(lambda m: m.get_type() == "HEARTBEAT" and m.custom_mode == number)
        return True


def _port(endpoint) -> int:
    return int(endpoint.addresses[0].rsplit(":", 1)[1])


@pytest.mark.parametrize(
    "kind", [M.MAVLink_radio_status_message, M.MAVLink_radio_message], ids=["RADIO_STATUS", "RADIO"]
)
def test_an_unsigned_radio_status_claiming_our_id_does_not_lock_the_station_out(signed_vehicle, kind):
    gcs = _Station(_port(signed_vehicle))
    try:
        assert gcs.mode_is(5)  # FBWA: heard and answered, signed
        radio = new_codec(7, 1)  # unsigned, with the vehicle's own system id and autopilot component
        gcs.send(_frame(radio, kind(200, 180, 100, 60, 55, 0, 0)))
        gcs.send(_frame(gcs.signed, M.MAVLink_set_mode_message(7, 1, 15)))  # GUIDED, correctly signed
        assert gcs.mode_is(15)
        q = [0.9659258, -0.258819, 0.0, 0.0]  # 30 degrees of bank
        for _ in range(3):
            gcs.send(_frame(gcs.signed, M.MAVLink_set_attitude_target_message(0, 7, 1, 0b00000111, q, 0, 0, 0, 0.5)))
        deadline = time.monotonic() + 3.0
        while signed_vehicle.counters["setpoints_applied"] == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert signed_vehicle.counters["setpoints_applied"] >= 1
        assert signed_vehicle.counters["duplicate_system"] == 0
    finally:
        gcs.sock.close()


def test_a_signed_autopilot_claiming_our_id_is_still_refused(signed_vehicle):
    gcs = _Station(_port(signed_vehicle))
    impostor = _Station(_port(signed_vehicle))
    try:
        assert gcs.mode_is(5)
        twin = new_codec(7, 1, KEY, link_id=3)
        hb = M.MAVLink_heartbeat_message(M.MAV_TYPE_FIXED_WING, M.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 0, 3)
        impostor.send(_frame(twin, hb))
        gcs.wait_for(lambda m: m.get_type() == "STATUSTEXT" and "Duplicate SYSID" in m.text)
        assert signed_vehicle.counters["duplicate_system"] == 1
    finally:
        gcs.sock.close()
        impostor.sock.close()


# --- finding 5: per-source state and reflection on udpin ------------------------------------


@pytest.mark.parametrize("key", [None, KEY], ids=["unsigned", "signed"])
def test_garbage_from_3000_source_ports_leaves_bounded_parsers_and_is_never_answered(key):
    rng = random.Random(23)
    channel = Channel("udpin:127.0.0.1:0", new_codec(7, 1, key))
    target = channel.local_address
    kept = []  # the last senders stay open: they must not be sent telemetry
    try:
        for k in range(3000):
            sock = _udp()
            body = rng.randbytes(rng.randint(1, 120))
            if k % 3 == 0:
                body = b"\xfd" + body  # a MAVLink 2 start byte, then nonsense
            sock.sendto(body, target)
            if k >= 2980:
                kept.append(sock)
            else:
                sock.close()
            if k % 64 == 63:
                _pump(channel, 0.0)
                _pump(channel, 0.01)
        _pump(channel, 0.2)
        assert len(channel._parsers) <= MAX_PARSERS
        assert not channel.has_peers()
        channel.send_many([telemetry.heartbeat(0, False, 0)])
        assert [_receives(s, 0.02) for s in kept] == [b""] * len(kept)
    finally:
        channel.close()
        for sock in kept:
            sock.close()


def test_a_spoofed_short_datagram_gets_no_telemetry():
    channel = Channel("udpin:127.0.0.1:0", new_codec(7, 1))
    victim = _udp()
    try:
        victim.sendto(b"\xfd\x09\x00\x00\x00\xff\xbe\x00\x00", channel.local_address)  # 9 bytes
        _pump(channel, 0.2)
        channel.send_many([telemetry.heartbeat(0, False, 0)])
        assert _receives(victim) == b""
        assert channel.counters.garbage >= 1
    finally:
        channel.close()
        victim.close()


def _types(data: bytes) -> list[str]:
    return [m.get_type() for m in M.MAVLink(None).parse_buffer(data) or []]


def test_with_signing_only_a_signed_frame_makes_a_telemetry_destination():
    channel = Channel("udpin:127.0.0.1:0", new_codec(7, 1, KEY))
    unsigned, wrong_key, signed = _udp(), _udp(), _udp()
    try:
        unsigned.sendto(_frame(new_codec(250, 190), _gcs_heartbeat()), channel.local_address)
        wrong_key.sendto(_frame(new_codec(252, 190, signing_key("guess")), _gcs_heartbeat()), channel.local_address)
        signed.sendto(_frame(new_codec(251, 190, KEY), _gcs_heartbeat()), channel.local_address)
        _pump(channel, 0.2)
        position = M.MAVLink_global_position_int_message(0, 473977420, 85455940, 588000, 100000, 0, 0, 0, 0)
        for _ in range(2):
            channel.send_many([telemetry.heartbeat(0, False, 0), position])
        assert _types(_receives(signed)) == ["HEARTBEAT", "GLOBAL_POSITION_INT"]
        assert _types(_receives(signed)) == ["HEARTBEAT", "GLOBAL_POSITION_INT"]
        # Unproven stations get one heartbeat per frame they sent, never a position.
        for station in (unsigned, wrong_key):
            assert _types(_receives(station)) == ["HEARTBEAT"]
            assert _receives(station) == b""
    finally:
        channel.close()
        for sock in (unsigned, wrong_key, signed):
            sock.close()


def test_valid_senders_beyond_the_cap_evict_the_least_recent_and_parsers_stay_bounded():
    channel = Channel("udpin:127.0.0.1:0", new_codec(7, 1))
    socks = [_udp() for _ in range(MAX_PARSERS + 8)]
    try:
        for n, sock in enumerate(socks):
            sock.sendto(_frame(new_codec(200 + n % 50, 190), _gcs_heartbeat()), channel.local_address)
            _pump(channel, 0.01)
        _pump(channel, 0.1)
        assert len(channel._parsers) <= MAX_PARSERS
        channel.send_many([telemetry.heartbeat(0, False, 0)])
        got = [_receives(s, 0.05) != b"" for s in socks]
        assert got[-MAX_UDP_DESTINATIONS:] == [True] * MAX_UDP_DESTINATIONS  # the latest are served
        assert sum(got) == MAX_UDP_DESTINATIONS
    finally:
        channel.close()
        for sock in socks:
            sock.close()


# --- finding 5: TCP slots ------------------------------------------------------------------


def test_tcp_clients_trickling_bytes_are_dropped_after_2_s_and_a_real_station_then_connects():
    channel = Channel("tcpin:127.0.0.1:0", new_codec(7, 1))
    address = channel.local_address
    trickle = []
    try:
        for _ in range(MAX_TCP_CLIENTS):
            trickle.append(socket.create_connection(address, timeout=1.0))
            _pump(channel, 0.05)
        start = time.monotonic()
        while time.monotonic() - start < TCP_FIRST_FRAME_S + 0.5:
            for sock in trickle:
                try:
                    sock.send(b"\xfd")  # a start byte, never a frame
                except OSError:
                    pass
            _pump(channel, 0.2)
        gcs = socket.create_connection(address, timeout=1.0)
        trickle.append(gcs)
        gcs.sendall(_frame(new_codec(250, 190), _gcs_heartbeat()))
        _pump(channel, 0.3)
        channel.send_many([telemetry.heartbeat(0, False, 0)])
        gcs.settimeout(1.0)
        parsed = M.MAVLink(None).parse_buffer(gcs.recv(65535)) or []
        assert [m.get_type() for m in parsed] == ["HEARTBEAT"]
        assert len(channel._streams) == 1
        assert channel.counters.extra.get("tcp_no_frame", 0) == MAX_TCP_CLIENTS
    finally:
        channel.close()
        for sock in trickle:
            sock.close()
