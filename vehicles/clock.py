"""The scaled simulation clock of SPEC §9: simulated seconds = K x wall seconds."""

import math
import time

from vehicles.errors import VehicleConfigError


class ScaledClock:
    """Monotonic clock running ``time_scale`` times faster than the wall.

    ``slip`` gives up simulated time when the simulation cannot keep up, so an overloaded
    process runs slower than K instead of bursting to catch up. ``pause``/``resume`` stop and
    restart simulated time (a SITL aircraft waiting on the ground until it is armed).
    """

    def __init__(self, time_scale: float = 1.0, wall=time.monotonic, paused: bool = False):
        if not time_scale > 0:
            raise VehicleConfigError(f"time_scale must be > 0, got {time_scale!r}")
        self.time_scale = float(time_scale)
        self._wall = wall
        self._wall0 = wall()
        self._slipped_s = 0.0
        self._paused_at_s: float | None = 0.0 if paused else None

    @property
    def paused(self) -> bool:
        return self._paused_at_s is not None

    def restart(self) -> None:
        """Start counting from zero again (call when the simulation actually begins); a paused
        clock stays paused, at zero."""
        self._wall0 = self._wall()
        self._slipped_s = 0.0
        if self.paused:
            self._paused_at_s = 0.0

    def pause(self) -> None:
        """Stop simulated time where it is."""
        if not self.paused:
            self._paused_at_s = self.now_s()

    def resume(self) -> None:
        """Let simulated time run on from where it was paused (no jump)."""
        if self.paused:
            frozen, self._paused_at_s = self._paused_at_s, None
            self._slipped_s += self.now_s() - frozen

    def now_s(self) -> float:
        """Simulated seconds since the clock started."""
        if self._paused_at_s is not None:
            return self._paused_at_s
        return (self._wall() - self._wall0) * self.time_scale - self._slipped_s

    def wall_delay_s(self, sim_time_s: float) -> float:
        """Wall seconds until simulated time reaches ``sim_time_s`` (negative if past; infinite
        while paused short of it)."""
        now = self.now_s()
        if self.paused and sim_time_s > now:
            return math.inf
        return (sim_time_s - now) / self.time_scale

    def slip(self, sim_s: float) -> None:
        """Drop ``sim_s`` simulated seconds (the simulation fell behind)."""
        self._slipped_s += sim_s
