"""Frames due together go out together (``Channel.send_many``): one datagram per peer up to
``BATCH_BYTES``, the same frames in the same order for any MAVLink receiver, signed or not."""

import socket

import pytest
from pymavlink import mavutil

from vehicles.endpoint import telemetry
from vehicles.mavlink_io import BATCH_BYTES, Channel, new_codec, signing_key
from vehicles.mavlink_profile import mavlink as M

# real UDP sockets on loopback
pytestmark = pytest.mark.integration

KEY = signing_key("batching test")


def _receiver() -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(2.0)
    return sock


def _texts(n: int) -> list:
    return [telemetry.statustext(M.MAV_SEVERITY_INFO, f"frame {k:03d} " + "x" * 30) for k in range(n)]


@pytest.mark.parametrize("key", [None, KEY], ids=["unsigned", "signed"])
def test_frames_sent_together_share_one_datagram_and_all_decode_in_order(key):
    rx = _receiver()
    channel = Channel(f"udpout:127.0.0.1:{rx.getsockname()[1]}", new_codec(7, 1, key))
    try:
        channel.send_many([telemetry.heartbeat(0, False, 0), *_texts(3)])
        data, _ = rx.recvfrom(65535)
        parser = new_codec(200, 1, key)
        got = parser.parse_buffer(data)
        assert [m.get_type() for m in got] == ["HEARTBEAT", "STATUSTEXT", "STATUSTEXT", "STATUSTEXT"]
        assert [m.text.startswith(f"frame {k:03d}") for k, m in enumerate(got[1:])] == [True] * 3
        assert [m.get_seq() for m in got] == [0, 1, 2, 3]  # one sequence, as frame by frame
        assert channel.counters.sent == 4  # frames, not writes
    finally:
        channel.close()
        rx.close()


def test_a_long_batch_is_split_into_datagrams_under_the_mtu_without_cutting_a_frame():
    rx = _receiver()
    channel = Channel(f"udpout:127.0.0.1:{rx.getsockname()[1]}", new_codec(7, 1))
    try:
        channel.send_many(_texts(60))
        parser, sizes, texts = new_codec(200, 1), [], []
        while len(texts) < 60:
            data, _ = rx.recvfrom(65535)
            sizes.append(len(data))
            got = parser.parse_buffer(data)
            assert parser.buf_len() == 0  # every datagram ends on a frame boundary
            texts += [m.text[:9] for m in got]
        assert len(sizes) > 1 and max(sizes) <= BATCH_BYTES
        assert texts == [f"frame {k:03d}" for k in range(60)]
    finally:
        channel.close()
        rx.close()


def test_a_ground_station_reading_with_mavutil_sees_every_frame_of_a_batch():
    gcs = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255)
    port = gcs.port.getsockname()[1]
    channel = Channel(f"udpout:127.0.0.1:{port}", new_codec(7, 1))
    try:
        channel.send_many(_texts(5))
        texts = []
        for _ in range(5):
            msg = gcs.recv_match(type="STATUSTEXT", blocking=True, timeout=2.0)
            assert msg is not None, texts
            texts.append(msg.text[:9])
        assert texts == [f"frame {k:03d}" for k in range(5)]
    finally:
        channel.close()
        gcs.close()
