"""The swarm event message (schema 1): what an agent tells a ground station, one line at a time.

Published on ``circumnav/<swarm>/<id>/event`` (``KeySpace.event``) when something happens that an
operator reads rather than a neighbour steers by: the vehicle's STATUSTEXT, a mode change or
failsafe the agent saw (a pilot override, disarmed), and the agent's own events (out-neighbour
chosen or dropped, formation heard or timed out). Rare (a few per minute), so nothing here is on
the hot path. Wire form: a MessagePack array ``[1, id, time_s, kind, text, seq]`` (a msgspec
array-like struct tagged with its schema version). Decoding is strict, like the state message's:
anything not well-formed, finite and in range raises :class:`MessageRejected`.
"""

from __future__ import annotations

import math
import unicodedata
from typing import Literal

import msgspec

from mission.bus.drop import DropReason
from mission.bus.keys import ID_MAX, ID_MIN
from mission.bus.message import SEQ_MAX
from mission.bus.strict import decode_strict
from mission.errors import MessageRejected

EVENT_SCHEMA_VERSION = 1
EVENT_TEXT_MAX = 200  # characters; ArduPilot's STATUSTEXT chunks are 50, an agent's lines < 200
MAX_EVENT_BYTES = 1024  # 200 characters of UTF-8 are at most 800 bytes, plus the other fields
EVENT_KINDS = ("vehicle", "mode", "agent")

EventKind = Literal["vehicle", "mode", "agent"]


class EventMessage(msgspec.Struct, array_like=True, frozen=True, gc=False, tag=EVENT_SCHEMA_VERSION):
    """One event of aircraft ``id`` at vehicle time ``time_s``.

    ``kind``: ``"vehicle"`` (the autopilot's STATUSTEXT, as it sent it), ``"mode"`` (a mode change
    or failsafe the agent saw: who has the vehicle) or ``"agent"`` (the agent's own decisions).
    ``text``: 1-200 printable characters. ``seq``: the sender's event counter (1, 2, ...), stamped
    by the bus on publish."""

    id: int
    time_s: float
    kind: EventKind
    text: str
    seq: int = 0


_encoder = msgspec.msgpack.Encoder()
_decoder = msgspec.msgpack.Decoder(EventMessage)


def clean_text(text: str) -> str:
    """``text`` as an event carries it: control characters out, whitespace folded, at most 200 chars."""
    printable = "".join(" " if unicodedata.category(c)[0] == "C" else c for c in str(text))
    return " ".join(printable.split())[:EVENT_TEXT_MAX]


def validate_event(msg: EventMessage) -> EventMessage:
    """Return ``msg`` if it is a valid event; raise MessageRejected naming the rule otherwise."""

    def bad(detail: str) -> MessageRejected:
        return MessageRejected(DropReason.INVALID, f"event of aircraft {msg.id!r}: {detail}")

    if not math.isfinite(msg.time_s):
        raise MessageRejected(DropReason.NON_FINITE, f"event time_s is {msg.time_s!r}")
    if type(msg.id) is not int or not ID_MIN <= msg.id <= ID_MAX:
        raise bad(f"id must be in {ID_MIN}..{ID_MAX}")
    if msg.time_s < 0.0:
        raise bad("time_s must be >= 0")
    if not 0 <= msg.seq <= SEQ_MAX:
        raise bad(f"seq {msg.seq} outside 0..2**63-1")
    if not 1 <= len(msg.text) <= EVENT_TEXT_MAX or clean_text(msg.text) != msg.text:
        raise bad(f"text must be 1-{EVENT_TEXT_MAX} printable characters without runs of whitespace")
    return msg


def encode_event(msg: EventMessage) -> bytes:
    """MessagePack bytes of a valid ``msg``; raises MessageRejected if ``msg`` would be refused."""
    return _encoder.encode(validate_event(msg))


def decode_event(payload: bytes) -> EventMessage:
    """The EventMessage in ``payload``; raises MessageRejected (never anything else) if refused."""
    return decode_strict(
        payload, _decoder, max_bytes=MAX_EVENT_BYTES, version=EVENT_SCHEMA_VERSION, validate=validate_event
    )
