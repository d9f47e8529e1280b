"""SwarmBus: one process's zenoh session on the swarm bus.

Design (why it looks like this):
- No Python code runs on zenoh's threads. Every subscription is a zenoh ``RingChannel``: zenoh's
  Rust side drops the oldest sample when a ring is full instead of waiting for Python, so a busy
  or frozen caller can never stall the session (a slow Python callback would stall all of it).
  The caller drains the rings in :meth:`SwarmBus.poll` on its own thread, which also runs the
  presence callbacks. The class is therefore single-threaded: use it from one thread.
- Two state subscriptions: all states of the swarm (for neighbour selection; a ring large enough
  for several control periods) and, once chosen, a narrow ``RingChannel(NARROW_RING)`` on one aircraft
  (:meth:`follow`) so that the out-neighbour's latest state survives any flood on the wide one.
  The wide one can be dropped and taken up again (:meth:`listen_wide`): an agent steering from its
  out-neighbour needs no one else's state, and hearing N - 1 aircraft every tick is most of its
  cost in a large swarm.
- Presence is liveliness: each aircraft session holds the token ``.../<id>/alive``; a killed
  process's token vanishes within milliseconds, a frozen one after the zenoh lease.
- Every sample goes through an :class:`~mission.bus.inbox.Inbox`: decoded strictly, refused
  samples counted by reason, never raised.
- Signed bus (``BusConfig.trust_dir``): every state and presence claim this session puts is
  signed with the aircraft's key, every one received is verified first
  (:mod:`mission.bus.signing`), and a liveliness token counts as presence only while its
  aircraft proves itself (:mod:`mission.bus.presence`).
"""

from __future__ import annotations

import secrets
import time
from collections.abc import Callable

import msgspec
import zenoh

from mission.bus import message as wire
from mission.bus.config import BusConfig, session_config, zenoh_error_text
from mission.bus.event import EventKind, EventMessage
from mission.bus.event_channel import EventChannel
from mission.bus.inbox import BusStats, Heard, Inbox
from mission.bus.keys import check_aircraft_id
from mission.bus.message import NONCE_MAX, StateMessage
from mission.bus.plausible import Plausibility
from mission.bus.presence import CLAIM_PERIOD_S, Proofs, claim_body, token_holder_proven
from mission.bus.trust import load_trust
from mission.errors import BusError

CLAIM_RING = 1024

PresenceCallback = Callable[[int, bool], None]
PRESENCE_RING = 4096
# The followed aircraft's ring: about a second of a 10 000 msgs/s flood spread over its swarm (a ring of one
# would hold only the newest sample, which a flooder on the key would always win).
NARROW_RING = 2048
STATE_PRIORITY = zenoh.Priority.INTERACTIVE_HIGH
STATE_ENCODING = zenoh.Encoding(f"application/msgpack;circumnav.state.v{wire.SCHEMA_VERSION}")


class SwarmBus:
    """The swarm bus for aircraft ``own_id`` (None: an observer that only listens).

    ``listen_all``: subscribe to every aircraft's state (neighbour selection); False hears only
    the aircraft given to :meth:`follow` (a fixed out-neighbour). ``check_unique``: refuse to
    open if another session already holds this id's liveliness token (best effort: two sessions
    opened at the same instant can both pass). ``plausibility``: the scenario's limits on what a
    state may say (see :mod:`mission.bus.plausible`); None checks the wire and session rules only.

    Use as a context manager, ``with SwarmBus(BusConfig(...), own_id=3) as bus:`` (``open()``
    returns the bus itself, so ``with SwarmBus(cfg).open() as bus`` works too). The session is
    closed on exit whatever happens.
    """

    def __init__(
        self,
        config: BusConfig | None = None,
        own_id: int | None = None,
        *,
        listen_all: bool = True,
        check_unique: bool = True,
        plausibility: Plausibility | None = None,
    ):
        self.config = config or BusConfig()
        self.keys = self.config.keys
        self.own_id = None if own_id is None else check_aircraft_id(own_id, "own aircraft id")
        self._listen_all = listen_all
        self._check_unique = check_unique
        self._session: zenoh.Session | None = None
        self._publisher: zenoh.Publisher | None = None
        self._token: zenoh.LivelinessToken | None = None
        self._wide: zenoh.Subscriber | None = None
        self._narrow: zenoh.Subscriber | None = None
        self._narrow_id: int | None = None
        self._narrow_heard = False  # the narrow subscription has delivered since follow()
        self._presence_sub: zenoh.Subscriber | None = None
        self._events: EventChannel | None = None
        self._claims_sub: zenoh.Subscriber | None = None
        self._claim_pub: zenoh.Publisher | None = None
        self._last_claim = -1e9
        self.trust = None if self.config.trust_dir is None else load_trust(self.config.trust_dir, self.own_id)
        self._signer = None if self.trust is None else self.trust.signer
        verifier = None if self.trust is None else self.trust.verifier()
        self._proofs = None if verifier is None else Proofs(self.keys, verifier)
        self._verifier = verifier
        self._inbox = Inbox(self.keys, self.own_id, plausibility, verifier, self._proofs)
        self._tokens: set[int] = set()  # ids whose liveliness token is present
        self._state_key = None if self.own_id is None else self.keys.state(self.own_id)
        self._alive: set[int] = set()
        self._presence_callbacks: list[PresenceCallback] = []
        self._seq = 0
        self._nonce = 0
        self._own_s: float | None = None

    # -- lifecycle ------------------------------------------------------------------------------

    def open(self) -> SwarmBus:
        """Open the zenoh session, subscribe, declare presence. Raises BusError if it cannot."""
        if self._session is not None:
            return self
        conf = session_config(self.config)
        # A new session nonce per open: receivers see a restart, not an old sender gone backwards.
        self._nonce, self._seq = secrets.randbelow(NONCE_MAX) + 1, 0
        self._inbox.own_nonce = self._nonce
        try:
            self._session = zenoh.open(conf)
        except zenoh.ZError as exc:
            raise BusError(f"cannot join swarm bus {self._where()}: {zenoh_error_text(exc)}") from None
        try:
            self._declare()
        except BaseException:
            self.close()
            raise
        return self

    def _declare(self) -> None:
        session = self._require_open()
        try:
            # Before the liveliness subscriber: in zenoh 1.10 a liveliness get issued after a
            # liveliness subscriber on the same key space (history=True) returns no replies.
            if self._proofs is not None:  # before the check: a claim must be heard to count
                self._claims_sub = session.declare_subscriber(
                    self.keys.all_presence, zenoh.handlers.RingChannel(CLAIM_RING), allowed_origin=zenoh.Locality.REMOTE
                )
            if (
                self.own_id is not None
                and self._check_unique
                and self._id_taken(self.own_id)
                and self._proven(self.own_id)
            ):
                raise BusError(
                    f"aircraft id {self.own_id} is already present on swarm {self.config.swarm!r} "
                    "(another session holds its liveliness token)"
                )
            self._presence_sub = session.liveliness().declare_subscriber(
                self.keys.all_alive, zenoh.handlers.RingChannel(PRESENCE_RING), history=True
            )
            if self._listen_all:
                self._declare_wide()
            if self.own_id is not None:
                # Not express: with express (no batching) the router dropped ~40% of an all-to-all
                # burst at 50 aircraft x 20 Hz (bench/bench_bus.py); batched, 100%, same latency.
                # Above zenoh's default priority (DATA): each priority has its own queues on every
                # link, so a flood of default-priority traffic cannot push aircraft states out of
                # a busy router's queue towards a slow client (measured: bench/bench_flood.py).
                self._publisher = session.declare_publisher(
                    self.keys.state(self.own_id), encoding=STATE_ENCODING, priority=STATE_PRIORITY
                )
                self._token = session.liveliness().declare_token(self.keys.alive(self.own_id))
                if self._signer is not None:
                    self._claim_pub = session.declare_publisher(
                        self.keys.presence(self.own_id), priority=STATE_PRIORITY
                    )
                    self._claim()
            self._events = EventChannel(session, self.keys, self.own_id, self._signer, self._verifier)
        except zenoh.ZError as exc:
            raise BusError(f"swarm bus {self._where()}: {zenoh_error_text(exc)}") from None

    def _declare_wide(self) -> None:
        self._wide = self._require_open().declare_subscriber(
            self.keys.all_states,
            zenoh.handlers.RingChannel(self.config.state_ring),
            allowed_origin=zenoh.Locality.REMOTE,
        )

    def _proven(self, aircraft_id: int) -> bool:
        """A held token of ``aircraft_id``: on a signed bus, does its holder prove to be it?"""
        return self._proofs is None or token_holder_proven(self._session, self.keys, self._proofs.verifier, aircraft_id)

    def _claim(self) -> None:
        """Put a signed presence claim (see mission.bus.presence)."""
        pub, signer, own_id = self._claim_pub, self._signer, self.own_id
        assert pub is not None and signer is not None and own_id is not None  # _declare: a pub needs both
        now = time.time()
        self._last_claim = time.monotonic()
        key = self.keys.presence(own_id)
        pub.put(signer.seal(key, claim_body(own_id, self._nonce), now))

    def _id_taken(self, aircraft_id: int, timeout_s: float = 2.0) -> bool:
        replies = self._require_open().liveliness().get(self.keys.alive(aircraft_id), timeout=timeout_s)
        return any(reply.ok is not None for reply in replies)

    def close(self) -> None:
        """Undeclare everything and close the session (idempotent)."""
        session, self._session = self._session, None
        if session is None:
            return
        if self._events is not None:
            self._events.close()
            self._events = None
        entities = (self._token, self._claim_pub, self._publisher, self._narrow, self._wide, self._claims_sub,
                    self._presence_sub)  # fmt: skip
        for entity in entities:
            if entity is not None:
                try:
                    entity.undeclare()
                except zenoh.ZError:
                    pass  # the session is closing anyway; close() below releases it
        self._token = self._publisher = self._narrow = self._wide = self._presence_sub = None
        self._claim_pub = self._claims_sub = None
        session.close()

    def __enter__(self) -> SwarmBus:
        return self.open()

    def __exit__(self, *exc_info) -> None:
        self.close()

    @property
    def is_open(self) -> bool:
        return self._session is not None

    def _where(self) -> str:
        endpoints = ", ".join(self.config.connect) or "(from config)"
        return f"{self.config.swarm!r} at {endpoints}"

    def _require_open(self) -> zenoh.Session:
        if self._session is None:
            raise BusError("swarm bus is not open (use `with SwarmBus(...) as bus:`)")
        return self._session

    # -- events (mission/bus/event.py): what an operator reads, not what a neighbour steers by ---

    def publish_event(self, kind: EventKind, text: str, time_s: float) -> None:
        """Publish an event of this aircraft (``kind`` "vehicle", "mode" or "agent"); BusError if
        it cannot (an observer bus, a closed session, a bad kind)."""
        self._require_events().publish(kind, text, time_s)

    def listen_events(self) -> None:
        """Subscribe to every aircraft's events (ground stations; agents do not)."""
        self._require_events().listen()

    def _require_events(self) -> EventChannel:
        self._require_open()
        assert self._events is not None  # open means _declare finished (it closes on failure), events last
        return self._events

    def take_events(self) -> list[EventMessage]:
        """Valid events received since the last call (after ``listen_events``), in arrival order."""
        return [] if self._events is None else self._events.take()

    @property
    def events_dropped(self) -> dict[str, int]:
        """Received events refused, by reason (``DropReason`` values)."""
        return {} if self._events is None else dict(self._events.dropped)

    # -- publishing -----------------------------------------------------------------------------

    def publish_state(self, msg: StateMessage) -> int:
        """Publish this aircraft's state; the bus stamps ``seq``. Returns the seq used.

        Raises BusError if the bus is an observer, ``msg.id`` is not ``own_id``, or ``msg`` is not
        a valid message (for example a NaN from a bug upstream)."""
        self._require_open()
        if self._publisher is None:
            raise BusError("this swarm bus was opened without an aircraft id; it cannot publish")
        if msg.id != self.own_id:
            raise BusError(f"state of aircraft {msg.id} published by aircraft {self.own_id}")
        self._seq += 1
        payload = wire.encode(msgspec.structs.replace(msg, seq=self._seq, nonce=self._nonce))
        if self._signer is not None:
            assert self._state_key is not None  # set with own_id, without which there is no publisher
            payload = self._signer.seal(self._state_key, payload, time.time())
        try:
            self._publisher.put(payload)
        except zenoh.ZError as exc:
            raise BusError(f"publish on swarm bus failed: {zenoh_error_text(exc)}") from None
        return self._seq

    # -- subscriptions --------------------------------------------------------------------------

    def follow(self, aircraft_id: int | None) -> None:
        """Subscribe narrowly (latest sample only) to ``aircraft_id``; None stops following."""
        session = self._require_open()
        if aircraft_id is not None:
            check_aircraft_id(aircraft_id, "followed aircraft id")
        if aircraft_id == self._narrow_id:
            return
        if self._narrow is not None:
            now = time.monotonic()
            echo = None if self._narrow_id is None else self.keys.state(self._narrow_id)  # set together
            self._drain(self._narrow, now, NARROW_RING, echo, self._own_clock(now))
            self._narrow.undeclare()
            self._narrow = None
        self._narrow_id = aircraft_id
        self._narrow_heard = False
        if aircraft_id is not None:
            self._narrow = session.declare_subscriber(
                self.keys.state(aircraft_id),
                zenoh.handlers.RingChannel(NARROW_RING),
                allowed_origin=zenoh.Locality.REMOTE,
            )

    @property
    def following(self) -> int | None:
        return self._narrow_id

    @property
    def followed_heard(self) -> bool:
        """The subscription of :meth:`follow` has delivered a sample since it was made."""
        return self._narrow_heard

    def listen_wide(self, on: bool) -> None:
        """Hear every aircraft's state (``on``), or only the followed one's (off). For a bus
        opened with ``listen_all``; idempotent, so it can be called every tick. Off, the samples
        already in the wide ring are taken in first."""
        self._require_open()
        if not self._listen_all or on == (self._wide is not None):
            return
        try:
            if on:
                self._declare_wide()
            else:
                now = time.monotonic()
                echo = None if self._narrow_id is None else self.keys.state(self._narrow_id)
                wide = self._wide
                if wide is not None:  # on is False here, so there is one
                    self._drain(wide, now, self.config.state_ring, echo, self._own_clock(now))
                    self._wide = None
                    wide.undeclare()
        except zenoh.ZError as exc:
            raise BusError(f"swarm bus {self._where()}: {zenoh_error_text(exc)}") from None

    def _own_clock(self, now: float) -> float | None:
        """The receiver's vehicle clock senders are compared with: the aircraft's own time given
        to :meth:`poll`, else (an observer) ``config.clock_rate`` x this process's monotonic clock."""
        if self._own_s is not None:
            return self._own_s
        rate = self.config.clock_rate
        return None if rate is None else now * rate

    def poll(self, own_time_s: float | None = None) -> None:
        """Drain presence and state rings, update the latest states, run presence callbacks.

        ``own_time_s``: this aircraft's own vehicle time now (its latest telemetry stamp), against
        which a peer's clock is judged; an agent passes it every tick."""
        self._require_open()
        if own_time_s is not None:
            self._own_s = float(own_time_s)
        if self._claim_pub is not None and time.monotonic() - self._last_claim >= CLAIM_PERIOD_S:
            try:
                self._claim()
            except zenoh.ZError as exc:
                raise BusError(f"publish on swarm bus failed: {zenoh_error_text(exc)}") from None
        self._drain_presence()
        self._inbox.new_round()
        now = time.monotonic()
        own = self._own_clock(now)
        # Wide ring first, in arrival order, then the narrow ring's newest sample of the followed
        # aircraft: its copies in the other ring are then the same or older (counted duplicates).
        echo = None if self._narrow_id is None else self.keys.state(self._narrow_id)
        if self._wide is not None:
            self._drain(self._wide, now, self.config.state_ring, echo, own)
        if self._narrow is not None and self._drain(self._narrow, now, NARROW_RING, echo, own):
            self._narrow_heard = True

    def _drain(
        self,
        sub: zenoh.Subscriber,
        now: float,
        capacity: int = 0,
        echo_key: str | None = None,
        own_s: float | None = None,
    ) -> int:
        # At most one ring's worth per poll: samples arriving as fast as a starved process drains
        # them (a flood) must not keep it here forever; the rest wait for the next poll.
        limit = capacity or NARROW_RING
        count = 0
        wall = time.time()
        while count < limit and (sample := sub.try_recv()) is not None:
            count += 1
            key = str(sample.key_expr)
            self._inbox.ingest(
                key, sample.payload.to_bytes(), now, echo=key == echo_key, own_s=own_s, stamp=sample.timestamp,
                wall_s=wall,
            )  # fmt: skip
        if capacity and count >= capacity:
            self._inbox.ring_full += 1
        return count

    def _drain_presence(self) -> None:
        count = 0
        sub = self._presence_sub
        if sub is None:  # not declared (the bus is not open)
            return
        while count < PRESENCE_RING and (sample := sub.try_recv()) is not None:
            count += 1
            aircraft_id = self.keys.id_of(str(sample.key_expr), "alive")
            if aircraft_id is not None:
                if sample.kind == zenoh.SampleKind.PUT:
                    self._tokens.add(aircraft_id)
                else:
                    self._tokens.discard(aircraft_id)
        if count >= PRESENCE_RING:
            self._tokens = self._resync_presence()
        present = self._tokens
        if self._proofs is not None:
            assert self._claims_sub is not None  # _declare subscribes to claims first whenever there are proofs
            wall = time.time()
            while (claim := self._claims_sub.try_recv()) is not None:
                self._proofs.ingest(str(claim.key_expr), claim.payload.to_bytes(), wall)
            present = {i for i in self._tokens if i == self.own_id or self._proofs.proven(i, wall)}
        for aircraft_id in sorted(self._alive - present):
            self._set_presence(aircraft_id, False)
        for aircraft_id in sorted(present - self._alive):
            self._set_presence(aircraft_id, True)

    def _resync_presence(self) -> set[int]:
        """After a presence ring overflow: the true set of tokens.

        The subscriber is re-declared around the query (see the zenoh 1.10 note in _declare)."""
        session = self._require_open()
        if self._presence_sub is not None:
            self._presence_sub.undeclare()
        now_alive = set()
        for reply in session.liveliness().get(self.keys.all_alive, timeout=2.0):
            if reply.ok is not None and (aircraft_id := self.keys.id_of(str(reply.ok.key_expr), "alive")):
                now_alive.add(aircraft_id)
        self._presence_sub = session.liveliness().declare_subscriber(
            self.keys.all_alive, zenoh.handlers.RingChannel(PRESENCE_RING), history=True
        )
        return now_alive

    def _set_presence(self, aircraft_id: int, alive: bool) -> None:
        if alive == (aircraft_id in self._alive):
            return
        if alive:
            self._alive.add(aircraft_id)
        else:
            self._alive.discard(aircraft_id)
            self._inbox.forget(aircraft_id)
        for callback in list(self._presence_callbacks):
            callback(aircraft_id, alive)

    # -- queries --------------------------------------------------------------------------------

    def on_presence(self, callback: PresenceCallback) -> None:
        """Call ``callback(aircraft_id, alive)`` on each presence change, from :meth:`poll` (the
        caller's thread). It is called at once with ``alive=True`` for every aircraft known alive."""
        self._presence_callbacks.append(callback)
        for aircraft_id in sorted(self._alive):
            callback(aircraft_id, True)

    def alive_ids(self) -> frozenset[int]:
        """Ids whose liveliness token is present (this aircraft's own included). Polls first."""
        self.poll()
        return frozenset(self._alive)

    def latest(self, aircraft_id: int) -> Heard | None:
        """The latest valid state of ``aircraft_id`` heard so far, or None. Does not poll."""
        return self._inbox.latest.get(aircraft_id)

    def take_changed(self) -> set[int]:
        """The aircraft whose latest state was set (or forgotten) since the last call; empties the
        set. Does not poll."""
        changed, self._inbox.changed = self._inbox.changed, set()
        return changed

    def latest_all(self) -> dict[int, Heard]:
        """Latest valid state of every other aircraft heard so far (a copy). Does not poll."""
        return dict(self._inbox.latest)

    def first_heard_all(self) -> dict[int, Heard]:
        """The first valid state heard from each other aircraft in its current session (a copy):
        one sender's samples arrive in order, so this is the first it published after we
        subscribed. Does not poll."""
        return dict(self._inbox.first)

    def wait_until(self, predicate: Callable[[SwarmBus], bool], timeout_s: float, period_s: float = 0.005) -> bool:
        """Poll until ``predicate(self)`` is true (True) or ``timeout_s`` passes (False)."""
        deadline = time.monotonic() + timeout_s
        while True:
            self.poll()
            if predicate(self):
                return True
            if time.monotonic() >= deadline:
                return False
            time.sleep(period_s)

    @property
    def stats(self) -> BusStats:
        return self._inbox.stats()
