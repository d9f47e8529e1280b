"""Inbox: what a bus session keeps from received state samples, with no zenoh in it.

Pure bookkeeping (key check, strict decode, spoof and order checks, latest per id, counters), so
it is tested without a network and shared by every subscription of a session.
"""

from __future__ import annotations

import dataclasses
from collections import Counter

import msgspec

from mission.bus import message as wire
from mission.bus.keys import KeySpace
from mission.bus.message import DropReason, MessageRejected, StateMessage


class Heard(msgspec.Struct, frozen=True, gc=False):
    """A state message and when this process took it in (``time.monotonic()`` clock, s)."""

    msg: StateMessage
    heard_at_s: float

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

    @property
    def dropped_total(self) -> int:
        return sum(self.dropped.values())


class Inbox:
    """Latest valid state per aircraft of one swarm, as heard by aircraft ``own_id`` (or None)."""

    def __init__(self, keys: KeySpace, own_id: int | None = None):
        self.keys = keys
        self.own_id = own_id
        self.latest: dict[int, Heard] = {}
        self._last_seq: dict[int, int] = {}
        self.received = 0
        self.accepted = 0
        self.duplicates = 0
        self.ring_full = 0
        self.dropped: Counter[str] = Counter()

    def ingest(self, key: str, payload: bytes, now_s: float, echo: bool = False) -> DropReason | None:
        """Take in one sample; returns why it was dropped, or None. Never raises on bad input.

        ``echo``: the sample came through a second subscription to the same key, so an older seq
        is an expected copy (a duplicate), not an out-of-order sample."""
        self.received += 1
        reason = self._check(key, payload, now_s, echo)
        if reason is not None:
            self.dropped[reason.value] += 1
        return reason

    def _check(self, key: str, payload: bytes, now_s: float, echo: bool) -> DropReason | None:
        key_id = self.keys.id_of(key, "state")
        if key_id is None:
            return DropReason.BAD_KEY
        try:
            msg = wire.decode(payload)
        except MessageRejected as exc:
            return exc.reason
        if msg.id != key_id or msg.id == self.own_id:
            # Subscriptions are remote-only, so a sample with our own id is someone else's.
            return DropReason.SPOOFED
        last = self._last_seq.get(msg.id)
        if last is not None and msg.seq <= last:
            if msg.seq == last or echo:
                self.duplicates += 1
                return None
            return DropReason.OUT_OF_ORDER
        self._last_seq[msg.id] = msg.seq
        self.latest[msg.id] = Heard(msg, now_s)
        self.accepted += 1
        return None

    def forget(self, aircraft_id: int) -> None:
        """Drop what is known of an aircraft that left (a restarted one starts its seq again)."""
        self.latest.pop(aircraft_id, None)
        self._last_seq.pop(aircraft_id, None)

    def stats(self) -> BusStats:
        return BusStats(self.received, self.accepted, self.duplicates, dict(self.dropped), self.ring_full)
