"""The link emulator on loopback: loss and delay statistics with a seed, order on TCP,
partitions. Real sockets, the relay on its own loop thread."""

import random
import socket
import statistics
import threading
import time

import pytest

from mission.linkemu import LinkSpec, LinkSpecError, Relay, RelayThread, Route, parse_link_spec
from mission.linkemu.relay import best_effort_data

pytestmark = pytest.mark.integration
BE_FRAME = bytes([0x05]) + b"state"  # a zenoh best-effort FRAME header byte, then payload
RELIABLE_FRAME = bytes([0xA5]) + b"declare"


def test_spec_parsing_and_limits():
    assert parse_link_spec("loss=0.2,delay_ms=50,jitter_ms=20") == LinkSpec(0.2, 50.0, 20.0)
    assert parse_link_spec(" delay_ms = 5 ") == LinkSpec(0.0, 5.0, 0.0)
    for bad, words in [
        ("loss=1", r"\[0, 1\)"),
        ("loss=0.1,loss=0.2", "twice"),
        ("lose=0.1", "unknown key"),
        ("delay_ms=ten", "not a number"),
        ("delay_ms=10,jitter_ms=20", "negative delays"),
        ("", "nothing given"),
        ("delay_ms", "KEY=VALUE"),
    ]:
        with pytest.raises(LinkSpecError, match=words):
            parse_link_spec(bad)


def test_draws_have_the_asked_statistics():
    spec, rng = LinkSpec(0.2, 50.0, 20.0), random.Random(7)
    draws = [spec.draw(rng) for _ in range(20000)]
    kept = [d for d in draws if d is not None]
    assert abs(1 - len(kept) / len(draws) - 0.2) < 0.015
    assert abs(statistics.mean(kept) - 0.050) < 0.001
    assert 0.030 <= min(kept) and max(kept) <= 0.070
    assert [spec.draw(random.Random(3)) for _ in range(5)] == [spec.draw(random.Random(3)) for _ in range(5)]


def test_only_best_effort_frames_count_as_data():
    assert best_effort_data(BE_FRAME) and best_effort_data(bytes([0x06, 1]))
    assert not best_effort_data(RELIABLE_FRAME) and not best_effort_data(bytes([0x04])) and not best_effort_data(b"")


@pytest.fixture
def udp_echo():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(0.2)
    yield s
    s.close()


def _relay(routes, spec, seed=1, scale=1.0):
    rt = RelayThread(Relay(routes, spec, scale, seed))
    rt.start()
    return rt


def test_udp_loss_and_delay_through_the_relay(udp_echo):
    # Arrange: a relay in front of a UDP sink, 20% loss, 30 +- 10 ms; the sink read on its own
    # thread (a socket buffer holds only ~280 small datagrams).
    rt = _relay([Route((1, 2), "udp", "127.0.0.1", udp_echo.getsockname())], LinkSpec(0.2, 30.0, 10.0))
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    n, sent, arrived = 600, {}, []
    done = threading.Event()

    def sink():
        while not done.is_set():
            try:
                data, _ = udp_echo.recvfrom(100)
            except TimeoutError:
                continue
            arrived.append((time.monotonic(), data))

    reader = threading.Thread(target=sink, daemon=True)
    reader.start()
    try:
        # Act: numbered best-effort frames, and reliable ones that must never be lost.
        for k in range(n):
            sent[k] = time.monotonic()
            client.sendto(BE_FRAME + k.to_bytes(4, "big"), ("127.0.0.1", rt.ports[0]))
            client.sendto(RELIABLE_FRAME + k.to_bytes(4, "big"), ("127.0.0.1", rt.ports[0]))
            time.sleep(0.001)
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and sum(d[0] == 0xA5 for _, d in arrived) < n:
            time.sleep(0.05)
        time.sleep(0.1)  # the last best-effort ones are delayed as much as the last reliable one
        done.set()
        reader.join(2)
        be = [(t, int.from_bytes(d[-4:], "big")) for t, d in arrived if d[0] == 0x05]
        delays = [t - sent[k] for t, k in be]
        # Assert: ~20% of the data lost, none of the rest, delays around 30 ms and never below 20.
        assert sum(d[0] == 0xA5 for _, d in arrived) == n
        assert 0.12 < 1 - len(be) / n < 0.28
        assert min(delays) >= 0.019 and 0.025 < statistics.median(delays) < 0.2
        assert rt.relay.stats[(1, 2)].lost == n - len(be)
    finally:
        done.set()
        client.close()
        rt.stop()


def test_tcp_is_delayed_in_order_and_a_partition_cuts_it():
    server = socket.create_server(("127.0.0.1", 0))
    rt = _relay([Route((1, 2), "tcp", "127.0.0.1", server.getsockname())], LinkSpec(0.3, 20.0, 15.0), seed=5)
    try:
        client = socket.create_connection(("127.0.0.1", rt.ports[0]), timeout=5)
        conn, _ = server.accept()
        conn.settimeout(5)
        payload = b"".join(k.to_bytes(4, "big") for k in range(2000))
        t0 = time.monotonic()
        for k in range(0, len(payload), 40):  # 200 chunks over ~0.6 s: ~15 round-trip windows
            client.sendall(payload[k : k + 40])
            time.sleep(0.003)
        got = b""
        while len(got) < len(payload):
            got += conn.recv(65536)
        # Lossy TCP: every byte arrives, in order, later (retransmissions cost whole RTOs).
        assert got == payload and time.monotonic() - t0 >= 0.005
        assert rt.relay.stats[(1, 2)].lost > 0
        # Partition host 2: the connection is closed and a new one is refused until healed.
        rt.call(rt.relay.cut, 2)
        deadline = time.monotonic() + 5
        closed = False
        while time.monotonic() < deadline and not closed:
            try:
                closed = client.recv(10) == b""
            except (ConnectionResetError, TimeoutError):
                closed = True
        assert closed
        c2 = socket.create_connection(("127.0.0.1", rt.ports[0]), timeout=5)
        c2.settimeout(2)
        try:
            assert c2.recv(10) == b""
        except ConnectionResetError:
            pass
        c2.close()
        rt.call(rt.relay.heal, 2)
        time.sleep(0.05)  # the heal is posted to the relay's loop; a round trip below proves it
        c3 = socket.create_connection(("127.0.0.1", rt.ports[0]), timeout=5)
        conn3, _ = server.accept()
        c3.sendall(b"back")
        conn3.settimeout(5)
        assert conn3.recv(10) == b"back"
        for s in (client, conn, c3, conn3):
            s.close()
    finally:
        rt.stop()
        server.close()
