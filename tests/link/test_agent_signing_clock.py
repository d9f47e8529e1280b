"""Signed frames are stamped on real time (vehicles.signing.keep_on_time), so a station that joins a
long-running signed vehicle, or a second sender on the agent's signing stream, is not refused."""

import time

import pytest

from vehicles.mavlink_io import new_codec, signing_key
from vehicles.signing import keep_on_time, now_timestamp

from .conftest import port_of

# a vehicle endpoint and a link over real UDP sockets on loopback, on the wall clock
pytestmark = pytest.mark.integration

KEY = signing_key("clock test passphrase")
MINUTE = 6_000_000  # signing timestamp units (10 us)


def test_keep_on_time_moves_a_lagging_clock_up_and_never_back():
    codec = new_codec(1, 191, key=KEY)
    codec.signing.timestamp = now_timestamp() - 2 * MINUTE
    keep_on_time(codec)
    assert abs(codec.signing.timestamp - now_timestamp()) < 100_000  # within 1 s
    ahead = now_timestamp() + MINUTE
    codec.signing.timestamp = ahead
    keep_on_time(codec)
    assert codec.signing.timestamp == ahead  # strictly increasing beats real time
    unsigned = new_codec(1, 191)
    keep_on_time(unsigned)  # no key: nothing to do
    assert not unsigned.signing.sign_outgoing


def test_a_station_joining_a_long_running_signed_vehicle_is_accepted(vehicle_factory, link_factory):
    vehicle = vehicle_factory(signing_key=KEY)
    # Two minutes of uptime at a frame count that lags real time: what pymavlink's +1 per frame
    # gives a vehicle streaming ~60 frames/s. (Set directly: waiting two minutes is not a test.)
    for link in vehicle._links:
        link.channel.codec.signing.timestamp = now_timestamp() - 2 * MINUTE
    late = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}", signing_key=KEY)
    info = late.connect(timeout_s=5.0)
    assert info.system_id == 7
    assert late.counters.get("bad_signature", 0) == 0


def test_the_agents_frames_follow_real_time(vehicle_factory, link_factory):
    vehicle = vehicle_factory(signing_key=KEY)
    link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}", signing_key=KEY)
    link.connect(timeout_s=5.0)
    start = now_timestamp()
    deadline = time.monotonic() + 0.5
    while time.monotonic() < deadline:
        link.send_bank(0.0)
        time.sleep(0.05)
    # Ten frames in half a second: a counter would have moved 10 units, real time 50 000.
    assert link._channel.codec.signing.timestamp >= start + 40_000
