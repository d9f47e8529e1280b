"""The event side of a swarm bus session: publish this aircraft's events, read everyone's.

Owned by ``SwarmBus`` (declared when it opens, undeclared when it closes). Reading is opt-in
(``listen``: ground stations such as `mission monitor`; agents never read events), and every
received sample is decoded strictly: a key that does not name an aircraft, a payload whose id is
not the key's, or anything :func:`decode_event` refuses is dropped and counted by reason.

On a signed bus events travel in the same signed envelope as states (mission.bus.signing): the
sender seals each with its aircraft key, and a reader with the roster opens it before anything
else, so a host can put events only as its own aircraft (an unsigned one is dropped, counted
``unsigned``), as for states.
"""

from __future__ import annotations

import time
from collections import Counter

import msgspec
import zenoh

from mission.bus.event import (
    EVENT_SCHEMA_VERSION,
    MAX_EVENT_BYTES,
    EventKind,
    EventMessage,
    clean_text,
    decode_event,
    encode_event,
)
from mission.bus.keys import KeySpace
from mission.bus.message import DropReason
from mission.bus.signing import Signer, Verifier
from mission.errors import BusError, MessageRejected

EVENT_ENCODING = zenoh.Encoding(f"application/msgpack;circumnav.event.v{EVENT_SCHEMA_VERSION}")
EVENT_RING = 1024  # events are rare; a reader that polls at 10 Hz never comes near it


class EventChannel:
    def __init__(
        self,
        session: zenoh.Session,
        keys: KeySpace,
        own_id: int | None,
        signer: Signer | None = None,
        verifier: Verifier | None = None,
    ):
        self.keys = keys
        self.own_id = own_id
        self._signer = signer  # a signed bus: every event sealed with this aircraft's key
        self._verifier = verifier  # a signed bus: every event opened against the roster first
        self.dropped: Counter[str] = Counter()
        self._seq = 0
        self._publisher = (
            None if own_id is None else session.declare_publisher(keys.event(own_id), encoding=EVENT_ENCODING)
        )
        self._session = session
        self._subscriber: zenoh.Subscriber | None = None

    def publish(self, kind: EventKind, text: str, time_s: float) -> None:
        """Publish one event of this aircraft (text cleaned and cut to 200 characters)."""
        if self._publisher is None or self.own_id is None:  # the publisher exists iff own_id does
            raise BusError("this swarm bus was opened without an aircraft id; it cannot publish events")
        self._seq += 1
        try:
            msg = EventMessage(self.own_id, float(time_s), kind, clean_text(text) or "-", self._seq)
            body = encode_event(msg)
            if self._signer is not None:
                body = self._signer.seal(self.keys.event(self.own_id), body, time.time())
            self._publisher.put(body)
        except (MessageRejected, msgspec.ValidationError) as exc:
            raise BusError(f"event of aircraft {self.own_id} not published: {exc}") from None
        except zenoh.ZError as exc:
            raise BusError(f"publish of an event on the swarm bus failed: {exc}") from None

    def listen(self) -> None:
        if self._subscriber is None:
            self._subscriber = self._session.declare_subscriber(
                self.keys.all_events, zenoh.handlers.RingChannel(EVENT_RING)
            )

    def take(self) -> list[EventMessage]:
        """Every valid event received since the last call, in arrival order."""
        out = []
        while self._subscriber is not None and (sample := self._subscriber.try_recv()) is not None:
            key_id = self.keys.id_of(str(sample.key_expr), "event")
            if key_id is None:
                self.dropped[DropReason.BAD_KEY.value] += 1
                continue
            try:
                payload = sample.payload.to_bytes()
                if self._verifier is not None:
                    payload, _ = self._verifier.open(
                        str(sample.key_expr), key_id, payload, time.time(), MAX_EVENT_BYTES
                    )
                msg = decode_event(payload)
            except MessageRejected as exc:
                self.dropped[exc.reason.value] += 1
                continue
            if msg.id != key_id:
                self.dropped[DropReason.SPOOFED.value] += 1
                continue
            out.append(msg)
        return out

    def close(self) -> None:
        for entity in (self._publisher, self._subscriber):
            if entity is not None:
                try:
                    entity.undeclare()
                except zenoh.ZError:
                    pass  # the session is closing anyway
        self._publisher = self._subscriber = None
