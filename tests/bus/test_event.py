"""The event message (mission/bus/event.py): round trip, and every way a payload is refused."""

import math

import msgspec
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mission.bus import DropReason, EventMessage, KeySpace, MessageRejected, decode_event, encode_event
from mission.bus.event import EVENT_TEXT_MAX, MAX_EVENT_BYTES, clean_text


def test_round_trip_and_wire_form():
    msg = EventMessage(3, 12.5, "vehicle", "Fence breached", 7)
    payload = encode_event(msg)
    assert decode_event(payload) == msg
    assert msgspec.msgpack.decode(payload) == [1, 3, 12.5, "vehicle", "Fence breached", 7]
    assert KeySpace("s").event(3) == "circumnav/s/3/event" and KeySpace("s").all_events == "circumnav/s/*/event"
    assert KeySpace("s").id_of("circumnav/s/3/event", "event") == 3


@given(st.text(min_size=1, max_size=400))
def test_clean_text_is_always_accepted(text):
    cleaned = clean_text(text)
    if cleaned:
        assert decode_event(encode_event(EventMessage(1, 0.0, "agent", cleaned))).text == cleaned
        assert len(cleaned) <= EVENT_TEXT_MAX


def _reason(payload: bytes) -> DropReason:
    with pytest.raises(MessageRejected) as info:
        decode_event(payload)
    return info.value.reason


def _raw(*fields) -> bytes:
    return msgspec.msgpack.encode(list(fields))


@pytest.mark.parametrize(
    ("payload", "reason"),
    [
        (b"\xc1", DropReason.MALFORMED),
        (_raw(1, 3, 1.0, "vehicle"), DropReason.MALFORMED),  # too short
        (_raw(1, 3, 1.0, "radio", "x", 1), DropReason.MALFORMED),  # unknown kind
        (_raw(2, 3, 1.0, "vehicle", "x", 1), DropReason.VERSION),
        (_raw(1, 3, math.nan, "vehicle", "x", 1), DropReason.NON_FINITE),
        (_raw(1, 0, 1.0, "vehicle", "x", 1), DropReason.INVALID),  # id out of range
        (_raw(1, 3, -1.0, "vehicle", "x", 1), DropReason.INVALID),
        (_raw(1, 3, 1.0, "vehicle", "", 1), DropReason.INVALID),
        (_raw(1, 3, 1.0, "vehicle", "a\x00b", 1), DropReason.INVALID),  # control character
        (_raw(1, 3, 1.0, "vehicle", "x" * (EVENT_TEXT_MAX + 1), 1), DropReason.INVALID),
        (_raw(1, 3, 1.0, "vehicle", "x", -1), DropReason.INVALID),
        (b"\x90" * (MAX_EVENT_BYTES + 1), DropReason.OVERSIZED),
    ],
)
def test_refused_payloads_say_why(payload, reason):
    assert _reason(payload) == reason


def test_encode_refuses_what_decode_would():
    with pytest.raises(MessageRejected):
        encode_event(EventMessage(3, 1.0, "vehicle", "two  spaces"))
