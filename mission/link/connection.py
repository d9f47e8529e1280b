"""One MAVLink connection's plumbing: the socket, who reads it, waiting, sending and the heartbeat.

A receive thread takes in what arrives and sends our own 1 Hz HEARTBEAT (a vehicle on ``udpin``
learns our address from it). Inside ``with link.inline():`` (the agent's control loop) there is
no receive thread: every wait reads the sockets itself on the caller's thread and sends the
heartbeat when due, so one telemetry datagram wakes one thread instead of two (on a busy 2-core
machine the wake-ups, not the decoding, are the link's cost).

Every frame that arrives passes the vehicle's pin (:mod:`mission.link.pinning`) and then goes to
the one handler its protocol registered for its type (:meth:`MavlinkConnection.on`), under the
connection's condition, which wakes the waiters. The protocols (commands, parameters,
telemetry, steering) talk to the vehicle only through this class: ``send``, ``wait_for``,
``cond`` and ``check``.
"""

from __future__ import annotations

import contextlib
import select
import socket
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

from mission.errors import MissionError
from mission.link.pinning import VehiclePin
from vehicles.mavlink_fastpath import FastPath
from vehicles.mavlink_io import Channel, new_codec, parse_url
from vehicles.mavlink_profile import COMPANION_COMPONENT, FAST_PATH_MESSAGES, mavlink

M = mavlink
# Streams only kept as the latest sample (read when the next GLOBAL_POSITION_INT makes a state):
# no waiter wakes for them once connected, unless request_message() asked for one.
QUIET_STREAMS = frozenset({"ATTITUDE", "VFR_HUD", "SYS_STATUS", "SYSTEM_TIME", "GPS_RAW_INT", "WIND", "WIND_COV"})
HEARTBEAT_PERIOD_S = 1.0  # our own HEARTBEAT (the vehicle's link-loss check counts on it)
POLL_S = 0.1  # longest select: sockets() is asked again this often (a serial device comes back)
STOP_RECEIVER_S = 2.0  # inline(): how long the receive thread may take to finish its select

Handler = Callable[[Any], None]


class MavlinkConnection:
    """The sockets to one vehicle (``system_id`` at ``url``, pymavlink URL form) and who reads them.

    ``_on_received`` (every ``(message, peer)`` pair of one read) and ``_send`` (every frame we
    send) are the hooks a subclass may wrap (``mission.agent.tlog_link`` tees them to a .tlog).
    """

    def __init__(
        self,
        url: str,
        system_id: int,
        *,
        source_system: int | None = None,
        source_component: int = COMPANION_COMPONENT,
        signing_key: bytes | None = None,
    ):
        self.url = parse_url(url)
        self.system_id = int(system_id)
        self._source = (source_system if source_system is not None else self.system_id, source_component)
        self._key = signing_key
        self.pin = VehiclePin(self.system_id)
        self._channel: Channel | None = None
        self._send_lock = threading.Lock()
        self._cond = threading.Condition()
        self._thread: threading.Thread | None = None
        self._thread_stop: threading.Event | None = None  # set to end the current receive thread
        self._wake_r, self._wake_w = socket.socketpair()  # wakes the receive thread's select to stop it
        self._wake_r.setblocking(False)
        self._inline_owner: int | None = None  # thread ident reading the sockets itself (inline())
        self._next_heartbeat = 0.0  # monotonic; shared by the thread and inline reads (one cadence)
        self._closed = threading.Event()
        self._t0 = time.monotonic()
        # Written under self._cond by whoever reads the link (the receive thread, or the inline() owner).
        self._handlers: dict[str, Handler] = {}
        self._messages: dict[str, Any] = {}  # the latest message of each type
        self._requested: dict[str, int] = {}  # message name -> request_message() calls waiting for it

    # --- what the protocols use -------------------------------------------------------------
    def on(self, kind: str, handler: Handler) -> None:
        """Have ``handler(msg)`` take in every admitted message of type ``kind`` (under ``cond``)."""
        if kind in self._handlers:
            raise MissionError(f"link to system {self.system_id}: {kind} already has a handler")
        self._handlers[kind] = handler

    @property
    def cond(self) -> threading.Condition:
        """The lock every handler runs under; notified when a waiter may have what it waits for."""
        return self._cond

    @property
    def is_open(self) -> bool:
        return self._channel is not None

    @property
    def closed(self) -> bool:
        return self._closed.is_set()

    def send(self, msg) -> None:
        """Send one message to the vehicle (through the ``_send`` hook)."""
        self._send(msg)

    def ms(self) -> int:
        """Our own boot time in ms (a setpoint's ``time_boot_ms``)."""
        return int((time.monotonic() - self._t0) * 1000) & 0xFFFFFFFF

    def check(self) -> None:
        """Raise if the link cannot be trusted; the vehicle link says when (nothing here)."""

    def latest_message(self, name: str):
        """The latest message named ``name`` (None if none yet); call under ``cond``."""
        return self._messages.get(name)

    @contextlib.contextmanager
    def expecting(self, name: str) -> Iterator[None]:
        """While the block runs, a message named ``name`` wakes the waiters even if it is a quiet
        stream; the one held from before is dropped, so only a new one is found."""
        with self._cond:
            self._messages.pop(name, None)
            self._requested[name] = self._requested.get(name, 0) + 1
        try:
            yield
        finally:
            with self._cond:
                self._requested[name] -= 1
                if not self._requested[name]:
                    del self._requested[name]

    # --- opening, reading inline, closing -----------------------------------------------------
    def open(self, timeout_s: float = 10.0):
        """Open the socket and start receiving (``connect`` does this if needed)."""
        if self._channel is None:
            codec = new_codec(*self._source, key=self._key)
            self._channel = Channel(self.url, codec, connect_timeout_s=timeout_s)
            self._channel.fast_path = FastPath(FAST_PATH_MESSAGES)
            if self.url.kind == "udpout":
                # We know where the vehicle is: the address we send to. Pin it before anything
                # arrives, so a spoofer that speaks first cannot become "the vehicle".
                self.pin.pinned = (socket.gethostbyname(self.url.host), self.url.port)
            self._start_receiver()
        return self

    @contextlib.contextmanager
    def inline(self):
        """Read the link on this thread while the block runs: the receive thread is stopped and
        every wait (``wait_state``, commands, parameters, STATUSTEXTs, heartbeats) reads the
        sockets itself and sends our HEARTBEAT when due; ``state()`` takes in what has already
        arrived. Other threads may still read the state and counters, and their waits are woken
        by this thread's reads. On exit the receive thread runs again."""
        if self._channel is None:
            raise MissionError(f"link to system {self.system_id} is not open")
        if self._inline_owner is not None:
            raise MissionError(f"link to system {self.system_id} is already read inline")
        self._stop_receiver()
        self._inline_owner = threading.get_ident()
        try:
            yield self
        finally:
            self._inline_owner = None
            if not self._closed.is_set():
                self._start_receiver()

    @property
    def receiving_thread(self) -> threading.Thread | None:
        """The receive thread, None while the link is read inline (or not open)."""
        return self._thread

    @property
    def local_address(self) -> tuple[str, int]:
        """Our socket's address (for a ``udpin`` link opened on port 0)."""
        if self._channel is None:
            raise MissionError("link is not open")
        return self._channel.local_address

    @property
    def counters(self) -> dict:
        return self._channel.counters.as_dict() if self._channel else {}

    def close(self) -> None:
        self._closed.set()
        thread = self._thread
        if thread is not None and thread is not threading.current_thread():
            try:
                self._wake_w.send(b"\0")
            except OSError:
                pass
            thread.join(1.0)
        if self._channel is not None:
            self._channel.close()
        for sock in (self._wake_r, self._wake_w):
            sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def take_in_pending(self) -> None:
        """Inline on this thread: take in what has arrived meanwhile, as the receive thread would
        have (the agent judges a tick late by it), and our HEARTBEAT if due (a caller may poll,
        not wait). Elsewhere nothing: the receive thread does it."""
        if self._inline_owner == threading.get_ident():
            self._heartbeat_if_due(time.monotonic())
            self._read(0.0)

    def wait_for(self, predicate, timeout_s: float):
        """``predicate()`` (evaluated under the lock) once true, or its last value after ``timeout_s``.

        Inline on this thread, the wait reads the sockets itself: one select per datagram (no
        thread to wake, no condition to signal) and the HEARTBEAT when due. Any other thread
        waits on the condition, woken by whoever takes the messages in."""
        if self._inline_owner != threading.get_ident():
            with self._cond:
                return self._cond.wait_for(predicate, timeout=timeout_s)
        deadline = time.monotonic() + timeout_s
        while True:
            now = time.monotonic()
            until_heartbeat = self._heartbeat_if_due(now)
            with self._cond:
                result = predicate()
            if result or now >= deadline or self._closed.is_set():
                return result
            if not self._read(min(deadline - now, until_heartbeat, POLL_S)):
                self._closed.wait(min(deadline - now, POLL_S))  # closed under us: no busy loop

    # --- internals ------------------------------------------------------------------------
    def _send(self, msg) -> None:
        if self._channel is None:
            raise MissionError(f"link to system {self.system_id} is not connected")
        with self._send_lock:
            self._channel.send(msg)  # signed frames stamped on real time (vehicles.signing.keep_on_time)

    def _send_heartbeat(self) -> None:
        self._send(
            M.MAVLink_heartbeat_message(
                M.MAV_TYPE_ONBOARD_CONTROLLER, M.MAV_AUTOPILOT_INVALID, 0, 0, M.MAV_STATE_ACTIVE, 3
            )
        )

    def _heartbeat_if_due(self, now: float) -> float:
        """Send our HEARTBEAT if one is due; the seconds until the next is."""
        if now >= self._next_heartbeat:
            try:
                self._send_heartbeat()
            except OSError:
                pass
            self._next_heartbeat = now + HEARTBEAT_PERIOD_S
        return self._next_heartbeat - now

    def _read(self, wait_s: float, wake=None) -> bool:
        """Wait up to ``wait_s`` for the sockets (or ``wake``), take in what arrived; False if the
        channel is closed."""
        channel = self._channel
        if channel is None:
            return False
        try:
            ready, _, _ = select.select(channel.sockets() + ([wake] if wake is not None else []), [], [], wait_s)
        except (OSError, ValueError):
            return False
        for sock in ready:
            if sock is wake:
                continue
            self._on_received(channel.receive(sock))
        return True

    def _on_received(self, received: list) -> None:
        """Take in the ``(message, peer)`` pairs of one read (one datagram on UDP)."""
        for msg, peer in received:
            self._on_message(msg, peer)

    def _start_receiver(self) -> None:
        self._thread_stop = threading.Event()  # the new thread's own: taken as it starts
        self._thread = threading.Thread(target=self._receive_loop, name=f"link-{self.system_id}", daemon=True)
        self._thread.start()

    def _stop_receiver(self) -> None:
        thread, self._thread = self._thread, None
        if thread is None:
            return
        if self._thread_stop is not None:
            self._thread_stop.set()
        # Wake its select at once: waiting out a datagram or POLL_S delayed the agent's first tick
        # by up to 0.1 s wall, and the first position it publishes is the one the others' formation
        # snapshot takes (a 0.3 s later start at 3x put an 87 m/s leader 26 m from its t = 0 spot).
        try:
            self._wake_w.send(b"\0")
        except OSError:
            pass
        thread.join(STOP_RECEIVER_S)
        if thread.is_alive():  # two readers of one socket would split its datagrams between them
            self._thread = thread
            raise MissionError(f"link to system {self.system_id}: the receive thread did not stop")

    def _receive_loop(self) -> None:
        stop = self._thread_stop  # _stop_receiver joins this thread before another is started
        while not self._closed.is_set() and not (stop is not None and stop.is_set()):
            self._heartbeat_if_due(time.monotonic())
            if not self._read(POLL_S, wake=self._wake_r):
                break
        try:
            while self._wake_r.recv(64):  # drain the wake-up (non-blocking)
                pass
        except OSError:
            pass
        with self._cond:
            self._cond.notify_all()

    def _on_message(self, msg, peer) -> None:
        counters = self._channel.counters  # type: ignore[union-attr]  # only a read channel calls
        if not self.pin.from_vehicle(msg, counters):
            return
        kind = msg.get_type()
        with self._cond:
            if not self.pin.admit(peer, counters):
                if not self.pin.connected:
                    self._cond.notify_all()  # connect() refuses a second autopilot at once
                return
            handler = self._handlers.get(kind)
            if handler is not None:
                handler(msg)
            self._messages[kind] = msg
            # Wake the waiters (the control loop waits on every sample) only for what one of them
            # can be waiting for: a stream that no one waits on, once connected, wakes nobody
            # (ATTITUDE at the control rate would wake the control loop twice a tick for nothing).
            if not self.pin.connected or kind not in QUIET_STREAMS or kind in self._requested:
                self._cond.notify_all()
