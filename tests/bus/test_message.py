import math

import msgspec
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mission.bus import MAX_PAYLOAD_BYTES, SCHEMA_VERSION, DropReason, MessageRejected, StateMessage, decode, encode
from tests.bus.helpers import follower, leader

FLOAT_FIELDS = ["time_s", "x_m", "y_m", "lat_deg", "lon_deg", "alt_m", "gamma_rad", "speed_mps", "turn_rate_radps"]

finite = st.floats(allow_nan=False, allow_infinity=False, min_value=-1e7, max_value=1e7)
ids = st.integers(1, 250)


@st.composite
def valid_messages(draw) -> StateMessage:
    me = draw(ids)
    common = dict(
        time_s=draw(st.floats(0, 1e6)), x_m=draw(finite), y_m=draw(finite), lat_deg=draw(st.floats(-90, 90)),
        lon_deg=draw(st.floats(-180, 180)), alt_m=draw(finite), gamma_rad=draw(finite),
        speed_mps=draw(st.floats(0, 400)), turn_rate_radps=draw(finite), seq=draw(st.integers(0, 2**63 - 1)),
    )  # fmt: skip
    if draw(st.booleans()):
        return leader(me, **common)
    out = draw(ids.filter(lambda i: i != me))
    if draw(st.booleans()):
        return follower(me, out=out, hops=draw(st.integers(1, 250)), root=draw(ids.filter(lambda i: i != me)), **common)
    return follower(me, out=draw(st.none() | st.just(out)), hops=None, root=None, **common)


def reason_of(payload: bytes) -> DropReason:
    with pytest.raises(MessageRejected) as info:
        decode(payload)
    return info.value.reason


@given(valid_messages())
def test_round_trip_is_exact_and_small(msg):
    payload = encode(msg)

    assert decode(payload) == msg
    assert len(payload) <= MAX_PAYLOAD_BYTES


def test_wire_form_is_an_array_with_the_version_first():
    raw = msgspec.msgpack.decode(encode(follower(2)))

    assert raw[0] == SCHEMA_VERSION
    assert raw[1:4] == [2, "follower", 12.5]
    assert len(raw) == 22  # ..., seq, pilot_override, nonce, course_rad, ground_speed_mps, mode, autopilot


def test_course_and_ground_speed_are_optional_both_ways():
    """An older agent's 18 elements read with both None; ours add them, which it ignores."""
    old = msgspec.msgpack.decode(encode(follower(2)))[:18]
    msg = decode(msgspec.msgpack.encode(old))
    assert msg.course_rad is None and msg.ground_speed_mps is None
    windy = msgspec.structs.replace(follower(2), course_rad=1.25, ground_speed_mps=24.5)
    assert decode(encode(windy)).ground_speed_mps == 24.5
    bad = msgspec.structs.replace(follower(2), ground_speed_mps=-1.0)
    assert reason_of(msgspec.msgpack.Encoder().encode(bad)) is DropReason.INVALID


def test_extra_trailing_fields_are_ignored_for_forward_compatibility():
    raw = msgspec.msgpack.decode(encode(leader(1))) + ["a future field"]

    assert decode(msgspec.msgpack.encode(raw)) == leader(1)


def test_oversized_payload_is_refused_before_parsing():
    assert reason_of(b"\x00" * (MAX_PAYLOAD_BYTES + 1)) is DropReason.OVERSIZED


@pytest.mark.parametrize(
    "payload",
    [b"", b"\xc1", b"not msgpack at all", msgspec.msgpack.encode({"id": 1}), msgspec.msgpack.encode([SCHEMA_VERSION, "x"]),
     msgspec.msgpack.encode([SCHEMA_VERSION, 2, "pilot"] + [0.0] * 9 + [None, None, None, 1, 1])],
)  # fmt: skip
def test_malformed_payloads_are_refused(payload):
    assert reason_of(payload) is DropReason.MALFORMED


def test_other_schema_version_is_refused_as_version():
    raw = msgspec.msgpack.decode(encode(leader(1)))
    raw[0] = SCHEMA_VERSION + 1

    assert reason_of(msgspec.msgpack.encode(raw)) is DropReason.VERSION


@pytest.mark.parametrize("field", FLOAT_FIELDS)
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_floats_are_refused(field, value):
    raw = msgspec.msgpack.decode(encode(leader(1)))
    raw[1 + list(StateMessage.__struct_fields__).index(field)] = value

    assert reason_of(msgspec.msgpack.encode(raw)) is DropReason.NON_FINITE


@pytest.mark.parametrize(
    "msg",
    [
        leader(1, lat_deg=91.0), leader(1, lon_deg=-181.0), leader(1, speed_mps=-1.0), leader(1, time_s=-0.1),
        leader(1, seq=-1), leader(1, seq=2**63), leader(1, hops=1), leader(1, root_leader=2),
        leader(1, out_neighbour=2), follower(2, out=2), follower(2, hops=0), follower(2, root=2),
        follower(2, hops=None, root=1), follower(2, hops=3, root=None), follower(2, out=None),
        follower(2, out=251), leader(1, id=0), leader(251, root_leader=251),
    ],
)  # fmt: skip
def test_inconsistent_or_out_of_range_messages_are_refused_both_ways(msg):
    payload = msgspec.msgpack.encode(msg)  # bypasses encode()'s own check

    assert reason_of(payload) is DropReason.INVALID
    with pytest.raises(MessageRejected):
        encode(msg)


@given(st.binary(max_size=2 * MAX_PAYLOAD_BYTES))
def test_random_bytes_never_raise_anything_but_message_rejected(payload):
    try:
        decode(payload)
    except MessageRejected as exc:
        assert isinstance(exc.reason, DropReason)


msgpack_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(2**64), 2**64 - 1)
    | st.floats()
    | st.text(max_size=8)
    | st.binary(max_size=8),
    lambda inner: st.lists(inner, max_size=18) | st.dictionaries(st.text(max_size=4), inner, max_size=4),
    max_leaves=40,
)


@given(msgpack_values)
def test_random_msgpack_documents_never_raise_anything_but_message_rejected(value):
    try:
        payload = msgspec.msgpack.encode(value)
    except (OverflowError, msgspec.EncodeError):
        return
    try:
        decode(payload)
    except MessageRejected as exc:
        assert isinstance(exc.reason, DropReason)


# validate() takes a one-expression fast path for good messages; check_fully() is the rule-by-rule
# reference. They must agree on every message: same accept, same reason and text on a refusal.
# Messages: a valid one (leader, follower with a path, follower without) with up to three fields
# replaced by anything, plausible or not (so both paths are taken often).
_FIELDS = [f for f in StateMessage.__struct_fields__ if f != "pilot_override"]
_values = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-2, 260),
    st.sampled_from([0, 1, 2, 3, 250, 251, 2**63 - 1, 2**63, -1]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1.0, -1.0, 90.0, -90.0, 180.0, -180.5, 1e308, -1e308, 90.000001]),
    st.sampled_from(["leader", "follower"]),
)
_BASES = [leader(), leader(7), follower(), follower(3, out=2, hops=2, root=1), follower(out=None, hops=None, root=None)]


@settings(max_examples=1500, derandomize=True)
@given(base=st.sampled_from(_BASES), changes=st.dictionaries(st.sampled_from(_FIELDS), _values, max_size=3))
def test_validate_fast_path_agrees_with_the_full_checks(base, changes):
    from mission.bus.message import check_fully, validate

    msg = msgspec.structs.replace(base, **changes)

    def verdict(fn):
        try:
            return fn(msg) is msg, None
        except MessageRejected as exc:
            return False, (exc.reason, str(exc))
        except TypeError as exc:  # a str where a number goes: both refuse it the same way
            return False, ("TypeError", str(exc))

    assert verdict(validate) == verdict(check_fully)


def test_validate_fast_path_takes_good_messages():
    from mission.bus import message

    calls = []
    full = message.check_fully
    try:
        message.check_fully = lambda m: calls.append(m) or full(m)
        for msg in _BASES:
            assert message.validate(msg) is msg
    finally:
        message.check_fully = full
    assert calls == []  # every one of them took the fast path
