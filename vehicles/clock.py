"""The scaled simulation clock of docs/ARCHITECTURE.md#time: simulated seconds = K x wall seconds."""

import math
import time

from vehicles.errors import VehicleConfigError


class ScaledClock:
    """Monotonic clock running ``time_scale`` times faster than the wall.

    ``slip`` gives up simulated time when the simulation cannot keep up, so an overloaded
    process runs slower than K instead of bursting to catch up. ``pause``/``resume`` stop and
    restart simulated time (a SITL aircraft waiting on the ground until it is armed).

    ``set_grid(anchor_wall, quantum_s)`` keeps the clock's multiples of ``quantum_s`` (its
    physics steps) on one wall-clock grid, ``anchor_wall + m * quantum_s / K``, through every
    restart, resume and slip: clocks that share a grid step at the same instants, so vehicles
    served by one thread wake it once per step instead of once each. Each of those gives up
    less than one quantum of simulated time (a resume takes effect at the next grid instant).
    """

    def __init__(self, time_scale: float = 1.0, wall=time.monotonic, paused: bool = False):
        if not time_scale > 0:
            raise VehicleConfigError(f"time_scale must be > 0, got {time_scale!r}")
        self.time_scale = float(time_scale)
        self._wall = wall
        self._wall0 = wall()
        self._slipped_s = 0.0
        self._paused_at_s: float | None = 0.0 if paused else None
        self._grid: tuple[float, float] | None = None  # (anchor wall s, quantum simulated s)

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
        self._snap_to_grid()

    def set_grid(self, anchor_wall: float, quantum_s: float) -> None:
        """Put the multiples of ``quantum_s`` simulated seconds on the wall instants
        ``anchor_wall + m * quantum_s / time_scale`` from now on (see the class)."""
        if not (math.isfinite(anchor_wall) and quantum_s > 0 and math.isfinite(quantum_s)):
            raise VehicleConfigError(
                f"clock grid needs a finite anchor and quantum > 0, got {anchor_wall!r}, {quantum_s!r}"
            )
        self._grid = (float(anchor_wall), float(quantum_s))
        self._snap_to_grid()

    def _snap_to_grid(self) -> None:
        # Simulated time s is reached at wall0 + (s + slipped) / K: the multiples of q fall on the
        # grid when (wall0 - anchor) * K + slipped is a multiple of q. Only ever slip more (never
        # run simulated time ahead of the wall), by less than one q.
        if self._grid is None:
            return
        anchor, q = self._grid
        offset = (self._wall0 - anchor) * self.time_scale + self._slipped_s
        self._slipped_s += (-offset) % q

    def pause(self) -> None:
        """Stop simulated time where it is."""
        if not self.paused:
            self._paused_at_s = self.now_s()

    def resume(self) -> None:
        """Let simulated time run on from where it was paused (no jump)."""
        frozen = self._paused_at_s
        if frozen is not None:  # paused
            self._paused_at_s = None
            self._slipped_s += self.now_s() - frozen
            self._snap_to_grid()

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
        """Drop ``sim_s`` simulated seconds (the simulation fell behind); on a grid, up to its
        next instant."""
        self._slipped_s += sim_s
        self._snap_to_grid()
