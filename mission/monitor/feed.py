"""The monitor's bus side: a read-only swarm bus session in a thread, and the latest view of it.

The session never publishes and declares no liveliness token (``SwarmBus`` without an aircraft
id), so a monitor credential that may only subscribe is enough. The thread keeps what the page
needs that the bus forgets: the last state of an aircraft that left (its row turns stale instead
of vanishing) and each aircraft's trail. When the bus cannot be reached it retries once a second;
once joined, zenoh's client reconnects to a restarted router by itself.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from datetime import UTC, datetime

from mission.bus import BusConfig, Heard, SwarmBus
from mission.errors import BusError
from mission.monitor.events import EVENT_LOG, Event, changes, from_agent
from mission.monitor.view import Observed, ScenarioFacts, build_view

RETRY_S = 1.0
TRAIL_PERIOD_S = 0.25  # vehicle seconds between two trail points
TRAIL_POINTS = 1500  # 6 vehicle minutes at TRAIL_PERIOD_S (the page keeps as many)


class SwarmFeed:
    """Latest view of one swarm, refreshed every ``period_s`` wall seconds by a thread.

    Use as a context manager (the thread and the zenoh session end on exit). ``view()`` is safe
    to call from any thread.
    """

    def __init__(
        self,
        config: BusConfig,
        facts: ScenarioFacts | None = None,
        stale_after_s: float = 1.5,
        period_s: float = 0.1,
    ):
        self.config = config
        self.facts = facts
        self.stale_after_s = stale_after_s
        self.period_s = period_s
        self._last: dict[int, Heard] = {}
        self._trails: dict[int, deque] = {}
        self._trail_t: dict[int, float] = {}
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._rows: dict[int, dict] = {}  # the previous view's rows: what the events compare with
        self._events: deque[dict] = deque(maxlen=EVENT_LOG)
        self._bus_state = "connecting"
        self._event_seq = 0
        self._said: list[tuple[Event, float]] = []  # agents' events taken from the bus, not yet logged
        self._view: dict = {}
        self._publish(self._empty_view("connecting", ""))
        self.opened = threading.Event()  # set once the bus session is open

    # -- lifecycle ------------------------------------------------------------------------------

    def start(self) -> SwarmFeed:
        self._thread = threading.Thread(target=self._run, name="monitor-feed", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(10.0)
            self._thread = None

    def __enter__(self) -> SwarmFeed:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    # -- what the server reads -------------------------------------------------------------------

    def view(self) -> dict:
        with self._lock:
            return self._view

    def trails(self) -> dict[int, list[list[float]]]:
        """Every aircraft's trail so far, oldest first: ``{id: [[x_m, y_m, time_s], ...]}``."""
        with self._lock:
            return {i: [list(p) for p in t] for i, t in self._trails.items()}

    # -- the thread ------------------------------------------------------------------------------

    def _run(self) -> None:
        bus = None
        try:
            while not self._stop.is_set():
                if bus is None:
                    try:
                        bus = SwarmBus(self.config, listen_all=True).open()
                        bus.listen_events()
                        self.opened.set()
                    except BusError as exc:
                        self._publish(self._empty_view("connecting", str(exc)))
                        self._stop.wait(RETRY_S)
                        continue
                self._publish(self._refresh(bus))
                self._stop.wait(self.period_s)
        finally:
            if bus is not None:
                bus.close()  # an unclosed zenoh session hangs the process at exit

    def _publish(self, view: dict) -> None:
        rows = {r["id"]: r for r in view["aircraft"]}
        found = changes(self._rows, rows)
        state = view["bus"]["state"]
        if state != self._bus_state:
            level = "info" if state == "connected" else "bad"
            found.insert(
                0, Event(None, level, f"bus {state}{': ' + view['bus']['detail'] if view['bus']['detail'] else ''}")
            )
            self._bus_state = state
        self._rows = rows
        utc = datetime.now(UTC)
        stamp = utc.strftime("%H:%M:%S")
        said, self._said = self._said, []
        for e, vehicle_s in [(e, view["vehicle_time_s"]) for e in found] + said:
            self._event_seq += 1  # the page appends only the lines it has not shown yet
            self._events.append(
                {"seq": self._event_seq, "utc": stamp, "vehicle_s": vehicle_s, "id": e.aircraft,
                 "level": e.level, "text": e.text}
            )  # fmt: skip
        view["utc"] = utc.isoformat(timespec="seconds").replace("+00:00", "Z")
        view["events"] = list(self._events)
        with self._lock:
            self._view = view

    def _refresh(self, bus: SwarmBus) -> dict:
        alive = bus.alive_ids()  # polls the rings first
        self._said = [(from_agent(e.id, e.kind, e.text), e.time_s) for e in bus.take_events()]
        now = time.monotonic()
        for aircraft_id, heard in bus.latest_all().items():
            if self._last.get(aircraft_id) is not heard:
                self._last[aircraft_id] = heard
                self._add_trail_point(heard)
        observed = {i: Observed(h.msg, max(0.0, now - h.heard_at_s), i in alive) for i, h in self._last.items()}
        raised = {i: frozenset(a["kind"] for a in r["alerts"]) for i, r in self._rows.items()}
        view = build_view(observed, self.facts, self.stale_after_s, raised)
        newest = min((o.age_s for o in observed.values()), default=None)
        stats = bus.stats
        view["bus"] = {
            "state": "connected",
            "detail": "",
            "swarm": self.config.swarm,
            "endpoints": list(self.config.connect),
            "alive": len(alive),
            "newest_message_s": newest,
            "received": stats.received,
            "accepted": stats.accepted,
            "dropped": stats.dropped_total,
            "events_dropped": sum(bus.events_dropped.values()),
        }
        return view

    def _add_trail_point(self, heard: Heard) -> None:
        m = heard.msg
        last_t = self._trail_t.get(m.id)
        # A restarted aircraft's clock may start again: a step back is a new point, not a gap.
        if last_t is not None and 0.0 <= m.time_s - last_t < TRAIL_PERIOD_S:
            return
        self._trail_t[m.id] = m.time_s
        with self._lock:
            self._trails.setdefault(m.id, deque(maxlen=TRAIL_POINTS)).append((m.x_m, m.y_m, m.time_s))

    def _empty_view(self, state: str, detail: str) -> dict:
        view = build_view({}, self.facts, self.stale_after_s)
        if self._last:  # the bus went away after we had heard aircraft: keep them, stale
            now = time.monotonic()
            observed = {i: Observed(h.msg, now - h.heard_at_s, False) for i, h in self._last.items()}
            view = build_view(observed, self.facts, self.stale_after_s)
        view["bus"] = {
            "state": state,
            "detail": detail,
            "swarm": self.config.swarm,
            "endpoints": list(self.config.connect),
            "alive": 0,
            "newest_message_s": None,
            "received": 0,
            "accepted": 0,
            "dropped": 0,
        }
        return view
