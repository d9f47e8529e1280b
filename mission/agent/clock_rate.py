"""How fast the vehicle's clock runs against the wall clock (vehicle seconds per wall second). Pure.

A real autopilot's clock runs at 1; a simulator's at its time scale. The agent needs the rate to
turn a wall-clock interval (when a neighbour's state passed its router, against when our own
sample came in) into vehicle seconds. Measured from our own samples over a baseline of
``MIN_BASELINE_S`` to ``2 * REANCHOR_S`` of wall time: the jitter of when a sample is read
(milliseconds) is then a fraction of a percent of the rate. Only samples whose stamp advanced
count (a clock held before arming stands still), and a stamp that goes back (the vehicle
restarted) starts the measurement again.
"""

from __future__ import annotations

MIN_BASELINE_S = 1.0  # wall seconds of samples before a rate is given
REANCHOR_S = 5.0  # the baseline's start moves up every this many wall seconds (a slow change is followed)


class ClockRate:
    def __init__(self) -> None:
        self._reset()

    def _reset(self) -> None:
        self._anchor: tuple[float, float] | None = None  # (vehicle s, wall s) the rate is measured from
        self._next: tuple[float, float] | None = None  # the next anchor, taken REANCHOR_S after the current one
        self._last_t: float | None = None
        self.rate: float | None = None

    def update(self, vehicle_s: float, wall_s: float) -> float | None:
        """Take in one own sample (its vehicle stamp, the wall time it came in); the rate, or None
        while there is no baseline yet."""
        last = self._last_t
        if last is not None and vehicle_s <= last:
            if vehicle_s < last:  # the clock went back: a restarted vehicle, nothing learnt holds
                self._reset()
                self._last_t = vehicle_s
            elif self._anchor is not None and self._anchor[0] == vehicle_s:
                self._anchor = (vehicle_s, wall_s)  # standing still (held): the baseline starts when it runs
            return self.rate
        self._last_t = vehicle_s
        if self._anchor is None:
            self._anchor = (vehicle_s, wall_s)
            return self.rate
        t0, w0 = self._anchor
        if wall_s - w0 >= MIN_BASELINE_S and vehicle_s > t0:
            self.rate = (vehicle_s - t0) / (wall_s - w0)
        if self._next is None and wall_s - w0 >= REANCHOR_S:
            self._next = (vehicle_s, wall_s)
        elif self._next is not None and wall_s - self._next[1] >= REANCHOR_S:
            self._anchor, self._next = self._next, (vehicle_s, wall_s)
        return self.rate
