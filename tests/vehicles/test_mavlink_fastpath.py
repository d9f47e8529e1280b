"""The MAVLink fast path gives exactly what pymavlink gives, or steps aside having changed nothing.

Every test runs the same datagrams through two channels with the same key: one with the fast
path, one without (pymavlink alone). Their outputs (message types, every attribute, the headers),
their counters and their signing state must be identical, whatever the datagram: good
telemetry, other messages mixed in, flipped bytes, cut or padded datagrams, replays, a wrong key.
"""

import math
import struct

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vehicles.mavlink_fastpath import FastPath
from vehicles.mavlink_io import Channel, new_codec
from vehicles.mavlink_profile import FAST_PATH_MESSAGES
from vehicles.mavlink_profile import mavlink as M
from vehicles.signing import key_from_passphrase

# real UDP sockets on loopback
pytestmark = pytest.mark.integration

KEY = key_from_passphrase("fast path test")
OTHER_KEY = key_from_passphrase("someone else")
PEER = ("127.0.0.1", 14550)
TYPES = [M.mavlink_map[getattr(M, f"MAVLINK_MSG_ID_{name}")] for name in FAST_PATH_MESSAGES]
SETPOINT = M.MAVLink_set_attitude_target_message  # has an array (q[4])
SLOW_ONLY = [M.MAVLink_statustext_message, M.MAVLink_command_ack_message]  # char fields / not on the path
_INT_RANGES = {
    "int8_t": (-(2**7), 2**7 - 1), "uint8_t": (0, 2**8 - 1), "int16_t": (-(2**15), 2**15 - 1),
    "uint16_t": (0, 2**16 - 1), "int32_t": (-(2**31), 2**31 - 1), "uint32_t": (0, 2**32 - 1),
    "int64_t": (-(2**63), 2**63 - 1), "uint64_t": (0, 2**64 - 1),
}  # fmt: skip


def _value(ftype: str):
    if ftype == "float":
        return st.floats(width=32)
    if ftype == "double":
        return st.floats()
    if ftype == "char":
        return st.binary(max_size=8)
    lo, hi = _INT_RANGES[ftype]
    return st.integers(lo, hi)


@st.composite
def messages(draw, types=TYPES):
    cls = draw(st.sampled_from(types))
    args = []
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths))  # pymavlink lists them in wire order
    for ftype, n in zip(cls.fieldtypes, (lengths[name] for name in cls.fieldnames)):
        if ftype == "char" and n:
            args.append(draw(st.binary(max_size=n)))
        elif n:
            args.append(draw(st.lists(_value(ftype), min_size=n, max_size=n)))
        else:
            args.append(draw(_value(ftype)))
    return cls(*args)


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, M.MAVLink_header):
        return a.__dict__ == b.__dict__
    return type(a) is type(b) and a == b


def _assert_same_messages(fast_out, slow_out) -> None:
    assert len(fast_out) == len(slow_out)
    for (f, fp), (s, sp) in zip(fast_out, slow_out):
        assert fp == sp and type(f) is type(s)
        assert f.__dict__.keys() == s.__dict__.keys()
        for k in s.__dict__:
            assert _same(f.__dict__[k], s.__dict__[k]), (s.get_type(), k, f.__dict__[k], s.__dict__[k])


class Pair:
    """Two receiving channels, the same key and peer: one with the fast path, one without."""

    def __init__(self, key, msgids=FAST_PATH_MESSAGES):
        self.fast = Channel("udpin:127.0.0.1:0", new_codec(255, 190, key=key))
        self.fast.fast_path = FastPath(msgids)
        self.slow = Channel("udpin:127.0.0.1:0", new_codec(255, 190, key=key))
        # one signing clock for both (each parser takes it from the moment it is made)
        self.slow._parser(PEER).signing.timestamp = self.fast._parser(PEER).signing.timestamp

    def feed(self, data: bytes):
        fast_out, slow_out = [], []
        self.fast._decode(data, PEER, fast_out, datagram=True)
        self.slow._decode(data, PEER, slow_out, datagram=True)
        _assert_same_messages(fast_out, slow_out)
        assert self.fast.counters.as_dict() == self.slow.counters.as_dict()
        fs, ss = self.fast._parser(PEER).signing, self.slow._parser(PEER).signing
        assert fs.stream_timestamps == ss.stream_timestamps and fs.timestamp == ss.timestamp
        return fast_out

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.fast.close()
        self.slow.close()


def _pack(codec, msg) -> bytes:
    buf = bytes(msg.pack(codec))
    codec.seq = (codec.seq + 1) % 256
    return buf


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    batches=st.lists(st.lists(messages(), min_size=1, max_size=4), min_size=1, max_size=4),
    signed=st.booleans(),
    sysid=st.integers(1, 255),
    compid=st.integers(0, 255),
)
def test_good_datagrams_decode_exactly_as_pymavlink_and_take_the_fast_path(batches, signed, sysid, compid):
    _fly_good(batches, signed, sysid, compid, FAST_PATH_MESSAGES)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    batches=st.lists(st.lists(messages([SETPOINT]), min_size=1, max_size=2), min_size=1, max_size=3),
    signed=st.booleans(),
)
def test_a_vehicles_setpoints_with_their_quaternion_array_decode_exactly_as_pymavlink(batches, signed):
    _fly_good(batches, signed, 255, 190, FAST_PATH_MESSAGES)


def _fly_good(batches, signed, sysid, compid, msgids):
    key = KEY if signed else None
    tx = new_codec(sysid, compid, key=key)
    with Pair(key, msgids) as pair:
        for batch in batches:
            out = pair.feed(b"".join(_pack(tx, m) for m in batch))
            assert [m.get_type() for m, _ in out] == [m.get_type() for m in batch]
        assert pair.fast.fast_path.taken == len(batches) and pair.fast.fast_path.passed == 0


@st.composite
def hostile_datagrams(draw):
    """A run of datagrams as a hostile or broken link delivers them."""
    tx = new_codec(draw(st.integers(1, 255)), 1, key=draw(st.sampled_from([KEY, OTHER_KEY, None])))
    sent = []
    out = []
    for _ in range(draw(st.integers(1, 6))):
        batch = draw(st.lists(messages(TYPES + SLOW_ONLY), min_size=1, max_size=3))
        data = b"".join(_pack(tx, m) for m in batch)
        sent.append(data)
        how = draw(st.sampled_from(["as is", "flip", "cut", "pad", "replay", "prefix"]))
        if how == "flip":
            i = draw(st.integers(0, len(data) - 1))
            data = data[:i] + bytes([data[i] ^ draw(st.integers(1, 255))]) + data[i + 1 :]
        elif how == "cut":
            data = data[: draw(st.integers(0, len(data) - 1))]
        elif how == "pad":
            data += draw(st.binary(min_size=1, max_size=20))
        elif how == "replay":
            data = draw(st.sampled_from(sent))
        elif how == "prefix":
            data = draw(st.binary(min_size=1, max_size=5)) + data
        out.append(data)
    return out


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(datagrams=hostile_datagrams(), signing=st.booleans())
def test_whatever_arrives_the_channel_with_the_fast_path_gives_what_pymavlink_gives(datagrams, signing):
    with Pair(KEY if signing else None) as pair:
        for data in datagrams:
            pair.feed(data)


def test_a_replayed_datagram_is_refused_as_pymavlink_refuses_it():
    tx = new_codec(7, 1, key=KEY)
    with Pair(KEY) as pair:
        msg = M.MAVLink_attitude_message(1000, 0.1, 0.0, 1.0, 0.0, 0.0, 0.0)
        data = _pack(tx, msg)
        assert len(pair.feed(data)) == 1
        assert pair.feed(data) == []  # the same timestamp again: a replay
        assert pair.fast.counters.bad_signature == 1
        assert pair.fast.fast_path.taken == 1 and pair.fast.fast_path.passed == 1


def test_frames_in_one_datagram_from_one_stream_must_each_move_its_timestamp_on():
    """Two copies of one signed frame in a datagram: pymavlink takes the first, refuses the second."""
    tx = new_codec(7, 1, key=KEY)
    with Pair(KEY) as pair:
        frame = _pack(tx, M.MAVLink_vfr_hud_message(20.0, 20.0, 90, 50, 100.0, 0.0))
        out = pair.feed(frame + frame)
        assert len(out) == 1 and pair.fast.counters.bad_signature == 1


def test_truncated_payload_zeros_come_back_as_zeros():
    """MAVLink 2 drops a payload's trailing zeros; the fast path pads them back as pymavlink does."""
    tx = new_codec(7, 1)
    with Pair(None) as pair:
        data = _pack(tx, M.MAVLink_global_position_int_message(5, 1, 0, 0, 0, 0, 0, 0, 0))
        assert data[1] < struct.calcsize("<IiiiihhhH")  # the length byte: zeros were dropped
        (msg, _), = pair.feed(data)  # fmt: skip
        assert (msg.time_boot_ms, msg.lat, msg.hdg) == (5, 1, 0)
        assert pair.fast.fast_path.taken == 1


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    msg=messages(TYPES),
    signed=st.booleans(),
    sysid=st.integers(0, 255),
    compid=st.integers(0, 255),
    seq=st.integers(0, 255),
    link_id=st.integers(0, 255),
    stamp=st.integers(0, 2**48 - 2),
)
def test_packing_makes_the_bytes_pymavlink_makes_and_leaves_the_message_as_it_does(
    msg, signed, sysid, compid, seq, link_id, stamp
):
    codecs = []
    for _ in range(2):
        codec = new_codec(sysid, compid, key=KEY if signed else None, link_id=link_id)
        codec.seq = seq
        codec.signing.timestamp = stamp
        codecs.append(codec)
    twin = type(msg).__new__(type(msg))
    twin.__dict__.update({k: (list(v) if isinstance(v, list) else v) for k, v in msg.__dict__.items()})
    fast = FastPath(FAST_PATH_MESSAGES).pack(twin, codecs[0])
    slow = bytes(msg.pack(codecs[1]))
    assert fast == slow
    assert codecs[0].signing.timestamp == codecs[1].signing.timestamp and codecs[0].seq == codecs[1].seq
    _assert_same_messages([(twin, None)], [(msg, None)])


def test_a_type_off_the_fast_path_is_left_to_pymavlink():
    msg = M.MAVLink_statustext_message(M.MAV_SEVERITY_INFO, b"hello")
    assert FastPath(FAST_PATH_MESSAGES).pack(msg, new_codec(1, 1)) is None
    with_fast = Channel("udpin:127.0.0.1:0", new_codec(1, 1))
    with_fast.fast_path = FastPath(FAST_PATH_MESSAGES)
    plain = Channel("udpin:127.0.0.1:0", new_codec(1, 1))
    try:
        assert with_fast._pack(msg) == plain._pack(msg)
    finally:
        with_fast.close()
        plain.close()
