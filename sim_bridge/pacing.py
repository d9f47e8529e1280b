"""Pace a backend to wall clock x time scale (the backend itself is not self-pacing).

The endpoint owns pacing; this helper is for an endpoint (or a script) that wants it:
``pacer.wait_until_due(sim_time_s)`` sleeps until wall time catches up with
``sim_time_s / time_scale``, and reports how far behind the simulation has fallen.
"""

import time
from dataclasses import dataclass, field


@dataclass
class Pacer:
    """Maps simulated seconds to wall seconds at ``time_scale`` (2.0 = twice real time)."""

    time_scale: float = 1.0
    clock: object = time.monotonic  # injectable for tests
    sleep: object = time.sleep
    _t0_wall: float | None = field(default=None, init=False)
    _t0_sim: float = field(default=0.0, init=False)

    def __post_init__(self):
        if not self.time_scale > 0.0:
            raise ValueError(f"time_scale must be > 0, got {self.time_scale!r}")

    def start(self, sim_time_s: float = 0.0) -> None:
        self._t0_wall = self.clock()
        self._t0_sim = sim_time_s

    def lag_s(self, sim_time_s: float) -> float:
        """Wall seconds the simulation is behind schedule (negative: ahead)."""
        if self._t0_wall is None:
            self.start(sim_time_s)
        due = self._t0_wall + (sim_time_s - self._t0_sim) / self.time_scale
        return self.clock() - due

    def wait_until_due(self, sim_time_s: float) -> float:
        """Sleep until ``sim_time_s`` is due; return the lag (>= 0 means we could not keep up)."""
        lag = self.lag_s(sim_time_s)
        if lag < 0.0:
            self.sleep(-lag)
            return 0.0
        return lag
