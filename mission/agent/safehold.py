"""Safe hold: what a follower flies when it has no valid out-neighbour (its neighbour is gone and
no other qualifies, or its bus is gone, so it hears nobody).

Flying wings-level there is a fly-away. Instead the agent commands a steady orbit where the
aircraft is: a constant turn at ``HOLD_FRACTION`` of its limit on the side with more authority
(the damaged side is never the one used). Why the agent commands it rather than stopping its
setpoints so that the vehicle's own 3 s loiter takes over: the orbit starts at the very tick
the neighbour is lost (no 3 s of straight flight, no 3 s of stale bank), the agent keeps
steering ownership, and it rejoins on the first tick a valid neighbour is back. A dead or frozen
agent cannot command anything: that case is the vehicle's own failsafe ladder (SPEC §11).

Pure: no I/O, no clocks.
"""

from __future__ import annotations

from dataclasses import dataclass

HOLD_FRACTION = 0.5  # of the turn-rate limit: room to spare for wind and for the inner loops


def hold_turn_rate(u_min: float, u_max: float, fraction: float = HOLD_FRACTION) -> float:
    """Turn rate (rad/s, + left) of the hold orbit for limits ``[u_min, u_max]`` (u_min < 0 < u_max)."""
    return fraction * (u_max if u_max >= -u_min else u_min)


@dataclass
class SafeHold:
    """Tracks whether the follower is holding; :meth:`update` returns the 'why' events."""

    holding: bool = False
    since_s: float | None = None

    def update(self, now_s: float, need_hold: bool, why: str) -> list[str]:
        if need_hold and not self.holding:
            self.holding, self.since_s = True, now_s
            return [f"safe hold: orbiting in place ({why})"]
        if not need_hold and self.holding:
            held = now_s - self.since_s
            self.holding, self.since_s = False, None
            return [f"safe hold ended after {held:.2f} s: {why}"]
        return []
