"""How an endpoint is served and talks on its links: the serve/advance cycle (clocks, physics,
timeouts, due telemetry) and the send/receive side of each link. Mixed into
:class:`vehicles.endpoint.core.VehicleEndpoint`, which owns the state these read.

Clocks: physics, streams, stamps and the setpoint timeout run on the scaled clock (see
``docs/reference/mavlink.md``, telemetry streams); heartbeats go out once per simulated second but at least once
per wall second, so link-loss detection (wall clock) never depends on the time scale.
"""

import logging
import threading
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from vehicles.mavlink_io import Channel
from vehicles.mavlink_profile import DEFAULT_STREAM_HZ
from vehicles.mavlink_profile import mavlink as M

from . import messages, modes, telemetry
from .loop import MAX_SELECT_S, ServeLoop
from .peers import UNSIGNED_ALLOWED, addressed_to_us
from .streams import LinkStreams

log = logging.getLogger("vehicles.endpoint.core")

MAX_LAG_WALL_S = 0.25  # wall time the loop may fall behind before it slips the clock
ERRORS_LOGGED_IN_FULL = 20  # unexpected errors logged with a traceback; then one line per 1000


@dataclass
class Link:
    """One MAVLink link of the endpoint: its channel and its stream schedule."""

    index: int
    channel: Channel
    streams: LinkStreams = field(default_factory=LinkStreams)


class Serving:
    """The serve loop's side of an endpoint."""

    _sim_s: float  # simulated seconds since start (the endpoint's)

    if TYPE_CHECKING:  # a mixin: the attributes are VehicleEndpoint's (vehicles.endpoint.core)

        def __getattr__(self, name: str) -> Any: ...

    # --- public: serving --------------------------------------------------------------------
    def run(self, stop: threading.Event | None = None) -> None:
        """Serve until ``stop`` (or ``self.stop()``) is set; closes the sockets on the way out."""
        stop = stop or self._stop
        if self._sim_s == 0.0:
            self.clock.restart()
        loop = ServeLoop([self])
        try:
            while not stop.is_set() and not self._stop.is_set():
                loop.once()
        finally:
            self.close()

    def start(self):
        """Serve in a daemon thread (tests, benchmarks)."""
        self._thread = threading.Thread(target=self.run, name=f"vehicle-{self.system_id}", daemon=True)
        self._thread.start()
        return self

    def stop(self, timeout_s: float = 2.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout_s)

    def close(self) -> None:
        for link in self._links:
            link.channel.close()
        if self.tlog is not None:
            self.tlog.close()

    def _unexpected(self, exc: Exception, context: str) -> None:
        """Log an error nothing should have raised, with what caused it, and keep serving."""
        self.counters["handler_errors"] += 1
        n = self.counters["handler_errors"]
        if n <= ERRORS_LOGGED_IN_FULL:
            log.error("vehicle %d: unexpected error %s: %r", self.system_id, context, exc, exc_info=exc)
        elif n % 1000 == 0:
            log.error("vehicle %d: %d unexpected errors so far; latest %s: %r", self.system_id, n, context, exc)

    def sockets(self) -> list:
        """Every socket this endpoint reads (for one ``select`` over many endpoints)."""
        return [s for link in self._links for s in link.channel.sockets()]

    @property
    def reads_on_arrival(self) -> bool:
        """True while held: input is then handled as it arrives (a ground station or an agent
        setting up waits for each answer). A flying vehicle reads its links once per physics
        step, just before the step, as an autopilot's scheduler loop does: what arrived since
        the last step is used by the next one either way, and a thread serving ten vehicles is
        then not woken by each of their setpoints (200 a second)."""
        return self.clock.paused

    def wall_wait_s(self, max_wait_s: float = MAX_SELECT_S) -> float:
        """Wall seconds until the next physics step, capped at ``max_wait_s``.

        Nothing else can be due sooner: streams and heartbeats go out from :meth:`advance` on
        the physics clock (a frame due between two steps goes with the next one). Waiting for a
        stream's own due time instead woke the loop to find nothing to send, again and again
        until the step came: a busy loop for 10 of every 50 ms of a 20 Hz stream on the 50 Hz
        grid, and for good on a link with no peer or a stream turned off (a vehicle waiting for
        its agent spun a whole core). While the clock is held, the cap paces the wall-clock
        streams."""
        return min(max_wait_s, max(0.0, self.clock.wall_delay_s(self._sim_s + self.dt_s)))

    def serve(self, ready) -> None:
        """Read and handle what is waiting on those of ``ready`` that are ours."""
        for link in self._links:
            for sock in link.channel.sockets():
                if sock in ready:
                    for msg, peer in link.channel.receive(sock):
                        try:
                            self._handle(link, msg, peer)
                        except Exception as exc:  # noqa: BLE001  (logged with the message; keep serving)
                            self._unexpected(exc, f"handling {msg} from {peer}")

    def advance(self) -> None:
        """Physics up to the scaled clock's now, then timeouts and due telemetry."""
        try:
            self._advance()
        except Exception as exc:  # noqa: BLE001  (no exception leaves the loop, docs/guides/safety.md)
            self._unexpected(exc, "advancing")

    def _advance(self) -> None:
        now = self.clock.now_s()
        if now - self._sim_s > MAX_LAG_WALL_S * self.clock.time_scale:
            self.clock.slip(now - self._sim_s - self.dt_s)
            self.counters["clock_slips"] += 1
            now = self.clock.now_s()
        stepped = False
        while self._sim_s + self.dt_s <= now:
            self._nav.step(self._mode, self._sim_s, self._read_state, self.params, self._bank_limits)
            self.backend.step(self.dt_s)
            self._sim_s += self.dt_s
            stepped = True
        if stepped:
            self._state_cache = None
            self._check_setpoint_timeout()
            self._check_failsafes()
            self._check_fence()
            self._check_owner()
        self._send_due()

    def _release_hold(self) -> None:
        """First ARM under ``hold_until_armed``: the flight (and its clock) starts now, at t = 0."""
        self.clock.resume()
        for link in self._links:
            link.streams.release_hold(self._sim_s)
        self.statustext(M.MAV_SEVERITY_INFO, "Armed: simulation clock running")


class LinkIO:
    """Sending and receiving on the endpoint's links."""

    if TYPE_CHECKING:  # a mixin: the attributes are VehicleEndpoint's (vehicles.endpoint.core)

        def __getattr__(self, name: str) -> Any: ...

    # message type -> handler; another autopilot's profile (vehicles.px4) has its own table
    handlers = messages.HANDLERS
    # the streams a link starts with (msgid -> Hz) and their encoders: the profile's own
    stream_hz: dict[int, float] = DEFAULT_STREAM_HZ
    encoders = telemetry.ENCODERS

    # --- sending --------------------------------------------------------------------------
    def _send_due(self) -> None:
        """What is due on each link now, written together (``Channel.send_many``)."""
        now_wall = time.monotonic()
        held = self.clock.paused
        snap = None
        for link in self._links:
            if not link.channel.has_peers():
                continue
            due = []
            if link.streams.heartbeat_due(self._sim_s, now_wall):
                due += self._heartbeat(link, now_wall)
            for msgid in link.streams.take_due(self._sim_s, now_wall, held):
                snap = snap or self.snapshot()
                due.append(self.encoders[msgid](snap))
            link.channel.send_many(due)

    def _heartbeat(self, link: Link, now_wall: float) -> list:
        """The heartbeat due on ``link`` (with FENCE_STATUS while a fence is on, as ArduPilot)."""
        out = [
            telemetry.heartbeat(self._mode, self._armed, modes.base_mode(self._mode, self._armed), self._failsafes.any)
        ]
        link.streams.heartbeat_sent(self._sim_s, now_wall)
        if self.params["FENCE_ENABLE"] == 1:
            out.append(telemetry.fence_status(self.snapshot()))
        return out

    @property
    def links(self) -> list[Link]:
        return list(self._links)

    def broadcast(self, msg) -> None:
        for link in self._links:
            link.channel.send(msg)

    # --- receiving ------------------------------------------------------------------------
    def _allow_unsigned(self, _codec, msgid: int) -> bool:
        if msgid in UNSIGNED_ALLOWED:
            return True
        self.counters["unsigned_rejected"] += 1
        if msgid == M.MAVLINK_MSG_ID_SET_ATTITUDE_TARGET:
            self.counters["unsigned_setpoints"] += 1
        return False

    def _handle(self, link: Link, msg, peer) -> None:
        if self._peers.is_refused(link.index, peer):
            link.channel.counters.duplicate_system += 1
            return
        if self._peers.refuse_if_duplicate(link.index, peer, msg):
            link.channel.counters.duplicate_system += 1
            self.counters["duplicate_system"] += 1
            self.statustext(
                M.MAV_SEVERITY_CRITICAL, f"Duplicate SYSID {self.system_id} from {peer[0]}:{peer[1]}: ignored"
            )
            return
        if not addressed_to_us(msg, self.system_id):
            link.channel.counters.other_system += 1
            return
        handler = self.handlers.get(msg.get_type())
        if handler is not None:
            handler(self, link, msg, peer)
