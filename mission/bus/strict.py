"""The strict decode both bus messages share (state and event): size first, then the schema, then
the message's own rules, and every refusal a :class:`MessageRejected` naming why.

A payload that fails the schema is told apart as VERSION (an array whose first element is another
schema's version number: a newer or older peer, worth a clear log line) or MALFORMED (garbage).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import msgspec

from mission.bus.drop import DropReason
from mission.errors import MessageRejected

T = TypeVar("T")


def decode_strict(
    payload: bytes,
    decoder: msgspec.msgpack.Decoder,
    *,
    max_bytes: int,
    version: int,
    validate: Callable[[T], T],
) -> T:
    """``validate(decoder.decode(payload))``; raises MessageRejected (never anything else)."""
    if len(payload) > max_bytes:
        raise MessageRejected(DropReason.OVERSIZED, f"{len(payload)} bytes > {max_bytes}")
    try:
        msg = decoder.decode(payload)
    except (msgspec.DecodeError, msgspec.ValidationError) as exc:
        raise MessageRejected(classify_failure(payload, version), str(exc)) from None
    return validate(msg)


def classify_failure(payload: bytes, version: int) -> DropReason:
    """VERSION if ``payload`` looks like a message of a schema other than ``version``, else MALFORMED."""
    try:
        raw = msgspec.msgpack.decode(payload)
    except (msgspec.DecodeError, RecursionError):
        return DropReason.MALFORMED
    if isinstance(raw, list) and raw and isinstance(raw[0], int) and not isinstance(raw[0], bool):
        if raw[0] != version:
            return DropReason.VERSION
    return DropReason.MALFORMED
