"""The endpoints' serve loop: one thread serves one or many vehicles (one ``select``)."""

import math
import select
import threading
import time

MAX_SELECT_S = 0.05


def serve_many(endpoints: list, stop: threading.Event, max_wait_s: float = MAX_SELECT_S) -> None:
    """Serve several endpoints from one thread (one core); closes them on the way out.

    Their clocks start together on one wall-clock grid of their physics step
    (``ScaledClock.set_grid``), so the thread wakes once per step for all of them: ten vehicles
    on ten phases of a 50 Hz step woke it ~500 times a second, each time for one."""
    anchor = time.monotonic()
    for endpoint in endpoints:
        endpoint.clock.restart()
        endpoint.clock.set_grid(anchor, endpoint.dt_s)
    loop = ServeLoop(endpoints, max_wait_s)
    try:
        while not stop.is_set():
            loop.once()
    finally:
        for endpoint in endpoints:
            endpoint.close()


def _sleep_until_input(sockets: list, timeout_s: float) -> list:
    """The loop's one blocking wait: until one of ``sockets`` is readable or the timeout."""
    try:
        ready, _, _ = select.select(sockets, [], [], timeout_s)
    except (OSError, ValueError):  # a socket closed under us: the next pass reads them afresh
        time.sleep(min(timeout_s, 0.01))
        return []
    return ready


def _readable_now(sockets: list) -> list:
    try:
        return select.select(sockets, [], [], 0.0)[0]
    except (OSError, ValueError):
        return []


class ServeLoop:
    """One pass (:meth:`once`) serves the endpoints that are due: reads what waits on their
    sockets, then advances them (physics, timeouts, telemetry); then sleeps until the next one is
    due, waking early only for input to an endpoint that reads on arrival (a held vehicle)."""

    def __init__(self, endpoints: list, max_wait_s: float = MAX_SELECT_S):
        self.endpoints = list(endpoints)
        self.max_wait_s = max_wait_s
        self._due_wall = dict.fromkeys(self.endpoints, -math.inf)

    def once(self) -> None:
        try:
            self._once()
        except Exception as exc:  # noqa: BLE001  (no exception leaves the loop, docs/guides/safety.md)
            self.endpoints[0]._unexpected(exc, "serving")
            time.sleep(0.001)  # what failed may fail again: never spin on it

    def _once(self) -> None:
        now = time.monotonic()
        due = [e for e in self.endpoints if self._due_wall[e] <= now]
        if due:
            # Sockets are read afresh every pass (tcp clients come and go in serve and send), so
            # select never sees a closed one.
            sockets = [sock for e in due for sock in e.sockets()]
            ready = _readable_now(sockets) if sockets else []
            for endpoint in due:
                if ready:
                    try:
                        endpoint.serve(ready)
                    except Exception as exc:  # noqa: BLE001  (no exception leaves the loop, docs/guides/safety.md)
                        endpoint._unexpected(exc, "serving")
                endpoint.advance()
                self._due_wall[endpoint] = time.monotonic() + endpoint.wall_wait_s(self.max_wait_s)
        listening = {sock: e for e in self.endpoints if e.reads_on_arrival for sock in e.sockets()}
        wait = max(0.0, min(self._due_wall.values()) - time.monotonic())
        for sock in _sleep_until_input(list(listening), wait):
            self._due_wall[listening[sock]] = -math.inf  # served (and what it was told acted on) next pass
