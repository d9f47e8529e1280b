"""Safe hold: what a follower flies when it has no valid out-neighbour (its neighbour is gone and
no other qualifies, or its bus is gone, so it hears nobody).

Flying wings-level there is a fly-away. Instead the agent commands a steady orbit where the
aircraft is: a constant turn at ``HOLD_FRACTION`` of its limit on the side with more authority
(the damaged side is never the one used). Why the agent commands it rather than stopping its
setpoints so that the autopilot's own 3 s reversion takes over: the orbit starts at the very
tick the neighbour is lost (no 3 s of straight flight, no 3 s of stale bank), the agent keeps
steering ownership, and it rejoins on the first tick a valid neighbour is back. A dead or frozen
agent cannot command anything: then ArduPlane's own GUIDED timeout acts (mode_guided.cpp: 3 s
without a forced roll -> fly to the GUIDED target and loiter there). The agent made that target
its orbit about the circumnavigation target with a DO_REPOSITION (its radius, direction and
altitude layer) when it took the aircraft, so a dead agent's aircraft keeps circling the target.
ArduPlane has no setpoint-loss failsafe: its long failsafe (FS_LONG_ACTN) comes from lost RC or
lost ground-station heartbeats only (docs/reference/arduplane.md).

The agent's orbit in place is for short outages (a radio partition, a router restart). One that
lasts ``HOLD_TIMEOUT_S`` is no longer short: the agent then hands the aircraft over to the
autopilot by stopping its setpoints, which 3 s later flies the orbit about the target that the
agent's DO_REPOSITION set, as it would for a dead agent. If a valid neighbour comes back first,
the agent steers again at once (the vehicle is still in GUIDED); after a mode change by someone
else it waits for the operator to put it back into GUIDED (pilot override). On PX4 the hand-over
is a DO_REPOSITION into Hold and the take-back OFFBOARD again, through the link's profile
(:mod:`mission.agent.handover`).

Pure: no I/O, no clocks.
"""

from __future__ import annotations

from dataclasses import dataclass

HOLD_FRACTION = 0.5  # of the turn-rate limit: room to spare for wind and for the inner loops
HOLD_TIMEOUT_S = 30.0  # vehicle seconds of safe hold before the autopilot's own GUIDED orbit takes over


def hold_turn_rate(u_min: float, u_max: float, fraction: float = HOLD_FRACTION) -> float:
    """Turn rate (rad/s, + left) of the hold orbit for limits ``[u_min, u_max]`` (u_min < 0 < u_max)."""
    return fraction * (u_max if u_max >= -u_min else u_min)


@dataclass
class SafeHold:
    """Tracks whether the follower is holding and whether it has handed over to the autopilot
    (``handed_over``: send no setpoints); :meth:`update` returns the 'why' events."""

    timeout_s: float = HOLD_TIMEOUT_S
    holding: bool = False
    since_s: float | None = None
    handed_over: bool = False

    def update(self, now_s: float, need_hold: bool, why: str) -> list[str]:
        if need_hold and not self.holding:
            self.holding, self.since_s = True, now_s
            return [f"safe hold: orbiting in place ({why})"]
        if not need_hold and self.holding:
            held = now_s - (now_s if self.since_s is None else self.since_s)  # set whenever holding
            resumed = " (setpoints resume while the vehicle is in GUIDED)" if self.handed_over else ""
            self.holding, self.since_s, self.handed_over = False, None, False
            return [f"safe hold ended after {held:.2f} s: {why}{resumed}"]
        if (
            self.holding
            and not self.handed_over
            and self.since_s is not None
            and now_s - self.since_s >= self.timeout_s
        ):
            self.handed_over = True
            return [
                f"safe hold: no valid out-neighbour for {self.timeout_s:g} s; handing over to the autopilot "
                "(no more setpoints: 3 s later it flies its GUIDED target's orbit about the target)"
            ]
        return []


@dataclass(frozen=True)
class HoldOrbit:
    """The orbit the autopilot flies by itself when the agent is gone: its GUIDED target (set by
    the agent's DO_REPOSITION), in the scenario's ENU frame, ``altitude_m`` above home."""

    centre_m: tuple[float, float]
    radius_m: float
    ccw: bool
    altitude_m: float

    def describe(self) -> str:
        e, n = self.centre_m
        way = "counter-clockwise" if self.ccw else "clockwise"
        return f"{self.radius_m:.0f} m {way} about ({e:.0f}, {n:.0f}) at {self.altitude_m:g} m"


def hold_orbit(plan, vehicle_id: int) -> HoldOrbit | None:
    """The aircraft's own orbit about the circumnavigation target, as its plan expects it: the
    leader's orbit radius (or a follower's expected radius), the direction of its root leader's
    orbit (+1 counter-clockwise), at its own scenario altitude (its layer). None when the plan
    expects no radius for it (a follower with no path to a leader)."""
    vp = plan.vehicle(vehicle_id)
    spec = plan.scenario.vehicle(vehicle_id)
    leader = vp if vp.role == "leader" else (plan.vehicle(vp.root_leader) if vp.root_leader is not None else None)
    radius = vp.orbit_radius or vp.radius_expected
    direction = vp.orbit_direction or (leader.orbit_direction if leader is not None else None)
    if radius is None or not radius > 0 or direction is None:
        return None
    target = plan.scenario.world.target_m
    return HoldOrbit((float(target[0]), float(target[1])), float(radius), direction > 0, float(spec.altitude_m))
