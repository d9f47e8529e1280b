"""The scaled simulation clock of SPEC §9: simulated seconds = K x wall seconds."""

import time


class ScaledClock:
    """Monotonic clock running ``time_scale`` times faster than the wall.

    ``slip`` gives up simulated time when the simulation cannot keep up, so an overloaded
    process runs slower than K instead of bursting to catch up.
    """

    def __init__(self, time_scale: float = 1.0, wall=time.monotonic):
        if not time_scale > 0:
            raise ValueError(f"time_scale must be > 0, got {time_scale!r}")
        self.time_scale = float(time_scale)
        self._wall = wall
        self._wall0 = wall()
        self._slipped_s = 0.0

    def restart(self) -> None:
        """Start counting from zero again (call when the simulation actually begins)."""
        self._wall0 = self._wall()
        self._slipped_s = 0.0

    def now_s(self) -> float:
        """Simulated seconds since the clock started."""
        return (self._wall() - self._wall0) * self.time_scale - self._slipped_s

    def wall_delay_s(self, sim_time_s: float) -> float:
        """Wall seconds until simulated time reaches ``sim_time_s`` (negative if past)."""
        return (sim_time_s - self.now_s()) / self.time_scale

    def slip(self, sim_s: float) -> None:
        """Drop ``sim_s`` simulated seconds (the simulation fell behind)."""
        self._slipped_s += sim_s
