"""End-to-end signed bus messages: each aircraft signs what it puts with its own Ed25519 key.

Why: mutual TLS and the access-control list stop an *aircraft's* session from putting on another
aircraft's keys, but every router must be allowed to put everything (it forwards the other
routers' traffic, and zenoh's ACL judges the link a message arrives on, not who made it). A
router key sits on every aircraft host, so without a signature of its own a state message is only
as trustworthy as the least trustworthy host. zenoh 1.10 has no per-message authentication (its
TLS, user/password and ACL are all per link), so the stack signs: with a signature checked
against the swarm's roster of aircraft keys, a compromised host can speak only as its own aircraft.

Envelope (wire form, a MessagePack array of three, see ``docs/reference/bus.md``)::

    [body: bin, utc_ms: int, signature: bin(64)]

``body`` is the message as before (a schema-1 state message, or a presence claim); ``utc_ms``
the sender's wall clock (Unix milliseconds) when it signed; ``signature`` Ed25519 over
``DOMAIN || key expression || 0x00 || utc_ms (8 bytes, big-endian) || body``. The key expression
(swarm, aircraft id, leaf) is in the signed bytes, so a signature is valid on one key only: a
state cannot be replayed as a presence claim, nor on another swarm's or aircraft's key.

Receivers verify before anything else and refuse, counted by reason: no envelope (``unsigned``:
an old or an open-bus peer), a signature that does not verify against that aircraft's key
(``bad_signature``), and a time stamp outside the window around their own clock (``stale``: a
recording replayed later). Replays within the window are the session rules' job
(:mod:`mission.bus.plausible`: nonce and seq).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import msgspec
from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey, Ed25519PublicKey

from mission.bus.message import MAX_PAYLOAD_BYTES, DropReason, MessageRejected

DOMAIN = b"circumnav-bus-signed-v1\x00"
SIGNATURE_BYTES = 64
# body + the array's header, the time stamp and the signature's bin header: ~80 bytes more.
MAX_ENVELOPE_BYTES = MAX_PAYLOAD_BYTES + 96
# Wall seconds a signed time stamp may differ from the receiver's clock: hosts' clocks are NTP
# synchronised (milliseconds), so this is latency on a loaded machine plus margin. A recording
# replayed later than this is refused whatever it says.
REPLAY_WINDOW_S = 5.0
UTC_MS_MAX = 2**63 - 1

_encoder = msgspec.msgpack.Encoder()
_decoder = msgspec.msgpack.Decoder(tuple[bytes, int, bytes])
_ARRAY3 = 0x93  # fixarray(3): how every envelope starts, then its body's bin 8 / bin 16 header
_BIN_HEADERS = (0xC4, 0xC5)


def _signed_bytes(key: str, utc_ms: int, body: bytes) -> bytes:
    return b"".join((DOMAIN, key.encode(), b"\x00", utc_ms.to_bytes(8, "big"), body))


def is_envelope(payload: bytes) -> bool:
    """Cheap test: does ``payload`` start like an envelope (not like a bare schema-1 message)?"""
    return len(payload) > 2 and payload[0] == _ARRAY3 and payload[1] in _BIN_HEADERS


class Signer:
    """Signs what one aircraft puts. ``private_key``: its Ed25519 key (from ``mission keys``)."""

    def __init__(self, aircraft_id: int, private_key: Ed25519PrivateKey):
        self.aircraft_id = aircraft_id
        self._key = private_key

    def seal(self, key: str, body: bytes, utc_s: float) -> bytes:
        """The envelope of ``body`` to be put on ``key``, stamped ``utc_s`` (Unix seconds)."""
        utc_ms = int(utc_s * 1000.0)
        return _encoder.encode((body, utc_ms, self._key.sign(_signed_bytes(key, utc_ms, body))))


class Verifier:
    """Checks envelopes against the swarm's roster ``keys`` (aircraft id -> Ed25519 public key).

    ``window_s``: how far (wall seconds) a signed time stamp may be from the receiver's clock."""

    def __init__(self, keys: Mapping[int, Ed25519PublicKey], window_s: float = REPLAY_WINDOW_S):
        if not window_s > 0 or not math.isfinite(window_s):
            raise ValueError(f"replay window must be a positive number of seconds, got {window_s!r}")
        self.keys = dict(keys)
        self.window_s = window_s

    def open(
        self, key: str, aircraft_id: int, payload: bytes, wall_s: float, body_max: int | None = None
    ) -> tuple[bytes, float]:
        """The body of ``payload`` put on ``key`` by ``aircraft_id`` and its signed time (Unix s),
        if signed by that aircraft within the window of ``wall_s`` (the receiver's Unix time);
        else MessageRejected."""
        limit = MAX_ENVELOPE_BYTES if body_max is None else body_max + (MAX_ENVELOPE_BYTES - MAX_PAYLOAD_BYTES)
        if len(payload) > limit:
            raise MessageRejected(DropReason.OVERSIZED, f"{len(payload)} bytes > {limit}")
        if not is_envelope(payload):  # (a body over 255 bytes has a bin 16 header: still an envelope)
            raise MessageRejected(DropReason.UNSIGNED, f"aircraft {aircraft_id}: no signature (an unsigned peer?)")
        try:
            body, utc_ms, signature = _decoder.decode(payload)
        except (msgspec.DecodeError, msgspec.ValidationError) as exc:
            raise MessageRejected(DropReason.MALFORMED, f"envelope: {exc}") from None
        public = self.keys.get(aircraft_id)
        if public is None:
            raise MessageRejected(DropReason.BAD_SIGNATURE, f"aircraft {aircraft_id}: no signing key in the roster")
        if len(signature) != SIGNATURE_BYTES or not 0 <= utc_ms <= UTC_MS_MAX:
            raise MessageRejected(DropReason.MALFORMED, "envelope: signature or time stamp out of range")
        try:
            public.verify(signature, _signed_bytes(key, utc_ms, body))
        except InvalidSignature:
            raise MessageRejected(
                DropReason.BAD_SIGNATURE, f"aircraft {aircraft_id}: signature does not verify"
            ) from None
        skew = utc_ms / 1000.0 - wall_s
        if abs(skew) > self.window_s:
            raise MessageRejected(
                DropReason.STALE, f"aircraft {aircraft_id}: signed {skew:+.1f} s from now (window {self.window_s:g} s)"
            )
        return body, utc_ms / 1000.0
