"""Inbox: what a bus session keeps from received state samples, with no zenoh in it.

Pure bookkeeping (key check, on a signed bus the signature first (:mod:`mission.bus.signing`),
strict decode, spoof check, plausibility against the scenario, the per-sender session and order
rules of :mod:`mission.bus.plausible`, latest per id, counters), so it is tested without a
network and shared by every subscription of a session.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections import Counter

import msgspec

from mission.bus import message as wire
from mission.bus import signing
from mission.bus.keys import KeySpace
from mission.bus.message import DropReason, MessageRejected, StateMessage
from mission.bus.plausible import Plausibility, Sessions
from mission.bus.presence import Proofs
from mission.bus.signing import Verifier

log = logging.getLogger("mission.bus")
# Refusals said once per sender and reason (then only counted): a peer of the wrong kind on a
# signed bus is a deployment mistake or an attack, and either must be visible, not silent.
_SAID_ONCE = frozenset({DropReason.UNSIGNED, DropReason.BAD_SIGNATURE, DropReason.STALE, DropReason.REPLAY})

_NONCE_ENCODER = msgspec.msgpack.Encoder()  # the same canonical encoding as the sender's


def _unix_s(stamp) -> float | None:
    """A zenoh timestamp in Unix seconds; None if there is none or it is not a time at all (a
    sender may stamp its own samples: a year 30 000 must not raise out of the bus)."""
    if stamp is None:
        return None
    try:
        value = stamp.get_time().timestamp()
    except (OverflowError, ValueError, OSError, AttributeError, TypeError):
        return None
    return value if math.isfinite(value) else None


def _unwrap(payload: bytes) -> bytes:
    """On an open bus: the body of a signed peer's envelope (unverified: there is no roster to
    check it against), or the payload itself (an unsigned peer)."""
    if signing.is_envelope(payload):
        try:
            return _ENVELOPE.decode(payload)[0]
        except (msgspec.DecodeError, msgspec.ValidationError):
            raise MessageRejected(DropReason.MALFORMED, "envelope") from None
    return payload


_ENVELOPE = msgspec.msgpack.Decoder(tuple[bytes, int, bytes])


class Heard(msgspec.Struct, frozen=True, gc=False):
    """A state message and when this process took it in (``time.monotonic()`` clock, s).
    ``session``: the sender's session epoch here (1, 2, ...: it changes when the sender
    restarted, so whatever was learnt of its clock must be forgotten). ``relayed_utc``: when the
    first router on its way stamped it (zenoh's timestamp, Unix seconds of that router's clock;
    NTP-synchronised across hosts), None if no router did (peer-to-peer sessions)."""

    msg: StateMessage
    heard_at_s: float
    session: int = 0
    relayed_utc: float | None = None

    def age_s(self, now_s: float) -> float:
        return now_s - self.heard_at_s


@dataclasses.dataclass(frozen=True)
class BusStats:
    """Counters since open. ``received``: state samples taken in (= accepted + duplicates +
    dropped); ``accepted``: stored as latest; ``duplicates``: the same (id, seq) again, or an
    older copy of the followed aircraft through the second subscription, not an error; ``dropped``: refused
    samples by DropReason value; ``ring_full``: drains that found a ring full (zenoh may have
    overwritten older samples there)."""

    received: int
    accepted: int
    duplicates: int
    dropped: dict[str, int]
    ring_full: int
    restarts: int = 0  # sender restarts adopted (new session confirmed)

    @property
    def dropped_total(self) -> int:
        return sum(self.dropped.values())


FOREIGN_PER_ROUND = 8  # samples per sender and poll decoded in full although not of its session
KEY_CACHE_MAX = 4096


class Inbox:
    """Latest valid state per aircraft of one swarm, as heard by aircraft ``own_id`` (or None).
    ``policy``: the scenario's plausibility limits (None: only the wire and session rules).
    ``verifier``: the swarm's signing roster (a signed bus: every sample must be signed by the
    aircraft its key names); None: an open bus, samples unsigned (an envelope is opened unread).
    ``proofs``: where verified states count as presence proofs (signed bus)."""

    def __init__(
        self,
        keys: KeySpace,
        own_id: int | None = None,
        policy: Plausibility | None = None,
        verifier: Verifier | None = None,
        proofs: Proofs | None = None,
    ):
        self.keys = keys
        self.own_id = own_id
        self.own_nonce: int | None = None  # our current session's (set by the bus on open)
        self.policy = policy
        self.latest: dict[int, Heard] = {}
        self.changed: set[int] = set()  # ids whose latest was set or dropped since the owner last took them
        self.first: dict[int, Heard] = {}  # the first accepted state of each sender's current session
        self.sessions = Sessions(policy, signed=verifier is not None)
        self.received = 0
        self.accepted = 0
        self.duplicates = 0
        self.ring_full = 0
        self.dropped: Counter[str] = Counter()
        # Flood defence (cheap before costly): a state key's id, cached for the scenario's keys;
        # the wire bytes of each sender's current nonce, so a sample without them (another
        # session: a restart, or a flood) is decoded only ``foreign_budget`` times per round.
        self._key_ids: dict[str, int] = {}
        self._nonce_bytes: dict[int, bytes] = {}
        self._foreign: Counter[int] = Counter()
        self.foreign_budget = FOREIGN_PER_ROUND
        self.verifier = verifier
        self.proofs = proofs
        self._last_payload: dict[int, bytes] = {}  # the bytes last accepted per sender (copies: no verify)
        self._said: set[tuple[int, DropReason]] = set()

    def ingest(
        self,
        key: str,
        payload: bytes,
        now_s: float,
        echo: bool = False,
        own_s: float | None = None,
        stamp=None,
        wall_s: float | None = None,
    ) -> DropReason | None:
        """Take in one sample; returns why it was dropped, or None. Never raises on bad input.

        ``now_s``: this process's monotonic clock; ``own_s``: the receiver's vehicle clock (the
        time a sender's clock is compared with; None: unknown). ``echo``: the sample came through
        a second subscription to the same key, so an older seq is an expected copy (a duplicate),
        not an out-of-order sample. ``stamp``: the sample's zenoh timestamp (anything with
        ``get_time()`` giving an aware datetime), or None; read only for a sample kept.
        ``wall_s``: this process's Unix time, against which a signed time stamp is judged
        (required on a signed bus)."""
        self.received += 1
        reason = self._check(key, payload, now_s, echo, own_s, stamp, wall_s)
        if reason is not None:
            self.dropped[reason.value] += 1
        return reason

    def _say_once(self, key_id: int, exc: MessageRejected) -> None:
        if exc.reason in _SAID_ONCE and (key_id, exc.reason) not in self._said:
            self._said.add((key_id, exc.reason))
            log.warning("swarm bus: refused a state on aircraft %d's key: %s (counted as %r from now on)",
                        key_id, exc, exc.reason.value)  # fmt: skip

    def new_round(self) -> None:
        """Start a poll: the per-sender budget of foreign-session samples is full again."""
        self._foreign.clear()

    def _check(
        self, key: str, payload: bytes, now_s: float, echo: bool, own_s: float | None, stamp, wall_s
    ) -> DropReason | None:
        key_id = self._key_ids.get(key)
        if key_id is None:
            key_id = self.keys.id_of(key, "state")
            if key_id is None:
                return DropReason.BAD_KEY
            if len(self._key_ids) < KEY_CACHE_MAX:
                self._key_ids[key] = key_id
        known = self._nonce_bytes.get(key_id)
        if known is not None and known not in payload:
            # Not the sender's session: decode a few per poll (a restart is still noticed),
            # refuse the rest unread, so a flood costs a byte search per sample, not a decode.
            self._foreign[key_id] += 1
            if self._foreign[key_id] > self.foreign_budget:
                return DropReason.NEW_SESSION
        if payload == self._last_payload.get(key_id):
            self.duplicates += 1  # the very bytes accepted last (the second subscription's copy)
            return None
        signed_s = None
        try:
            if self.verifier is not None:
                wall = time.time() if wall_s is None else wall_s
                body, signed_s = self.verifier.open(key, key_id, payload, wall)
            else:
                body = _unwrap(payload)
            msg = wire.decode(body)
        except MessageRejected as exc:
            self._say_once(key_id, exc)
            return exc.reason
        if msg.id == self.own_id:
            # Subscriptions are remote-only, so a sample with our own id is someone else's, unless
            # it carries our own session nonce: then it is ours, looped back by the routers.
            return DropReason.ECHO if msg.id == key_id and msg.nonce == self.own_nonce else DropReason.SPOOFED
        if msg.id != key_id:
            return DropReason.SPOOFED
        if self.policy is not None and (reason := self.policy.check(msg)) is not None:
            return reason
        verdict, reason = self.sessions.check(msg, now_s, own_s, echo)
        if verdict == "duplicate":
            self.duplicates += 1
            return None
        if verdict == "drop":
            if reason is DropReason.REPLAY:
                self._say_once(key_id, MessageRejected(reason, f"session {msg.nonce} already ended"))
            return reason
        if signed_s is not None and self.proofs is not None:
            self.proofs.note(msg.id, signed_s)
        self._last_payload[msg.id] = payload
        relayed = _unix_s(stamp)
        heard = self.latest[msg.id] = Heard(msg, now_s, self.sessions.epoch[msg.id], relayed)
        self.changed.add(msg.id)
        first = self.first.get(msg.id)
        if first is None or first.session != heard.session:
            self.first[msg.id] = heard
        self.accepted += 1
        self._nonce_bytes[msg.id] = _NONCE_ENCODER.encode(msg.nonce)  # (a restart adopted: the new one)
        return None

    def forget(self, aircraft_id: int) -> None:
        """Drop what is known of an aircraft that left (a restarted one starts a new session)."""
        self.latest.pop(aircraft_id, None)
        self.changed.add(aircraft_id)
        self.first.pop(aircraft_id, None)
        self._nonce_bytes.pop(aircraft_id, None)
        self._last_payload.pop(aircraft_id, None)
        self.sessions.forget(aircraft_id)

    def stats(self) -> BusStats:
        return BusStats(
            self.received, self.accepted, self.duplicates, dict(self.dropped), self.ring_full, self.sessions.restarts
        )
