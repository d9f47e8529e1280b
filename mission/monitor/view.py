"""What the monitor page shows, computed from the latest state of each aircraft: pure, no I/O.

``build_view`` turns the latest state messages (and, when a scenario is given, what was planned
from it) into one JSON-ready dict: the target, each leader's orbit, and a row per aircraft with
its expected radius and turn rate, the errors against them and its alerts. Expectations come from
the scenario when it is given (SPEC §5: ``radius_expected`` is R for a leader and
``v_i/|omega_root|`` for a follower; ``turn_rate_expected`` is ``omega_root``), else from what the
messages carry (the root leader's own turn rate, the leaders' circles of curvature for the
target). Frames: ENU metres, radians, rad/s (+ = left); ages in wall seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mission.bus import StateMessage
from mission.monitor.geometry import MIN_TURN_RATE_RADPS, curvature_circle, estimate_target

# ArduPlane modes in which the vehicle, not the agent, is flying: the failsafe ladder's (SPEC §11).
FAILSAFE_MODES = frozenset({"LOITER", "RTL", "CIRCLE"})


@dataclass(frozen=True)
class Fence:
    """The scenario's geofence (SPEC §4 [safety]); altitudes in m above the origin, None = unset."""

    radius_m: float | None = None
    alt_min_m: float | None = None
    alt_max_m: float | None = None


@dataclass(frozen=True)
class ScenarioFacts:
    """What the monitor takes from a scenario and its plan (everything decided before flight)."""

    name: str
    target_m: tuple[float, float]
    origin_alt_m: float
    roles: dict[int, str]
    speed_mps: dict[int, float]
    orbits: dict[int, tuple[float, int]]  # leader id -> (radius m, direction +1 CCW / -1 CW)
    fence: Fence | None = None

    def leader_omega(self, leader_id: int) -> float | None:
        """The planned orbit turn rate of ``leader_id`` (rad/s, + = CCW), None if not a leader."""
        orbit = self.orbits.get(leader_id)
        speed = self.speed_mps.get(leader_id)
        if orbit is None or speed is None:
            return None
        radius, direction = orbit
        return direction * speed / radius


def facts_from_plan(plan) -> ScenarioFacts:
    """ScenarioFacts of a ``mission.plan.Plan``."""
    scenario = plan.scenario
    safety = scenario.safety
    fence = Fence(safety.fence_radius, safety.fence_alt_min, safety.fence_alt_max)
    return ScenarioFacts(
        name=scenario.name,
        target_m=tuple(float(c) for c in scenario.world.target_m),
        origin_alt_m=float(scenario.world.origin.alt_m),
        roles={v.id: v.role for v in scenario.vehicles},
        speed_mps={v.id: float(v.speed_mps) for v in scenario.vehicles},
        orbits={
            v.id: (float(v.orbit_radius), int(v.orbit_direction))
            for v in plan.vehicles
            if v.role == "leader" and v.orbit_radius is not None and v.orbit_direction is not None
        },
        fence=None if fence == Fence() else fence,
    )


@dataclass(frozen=True)
class Observed:
    """The latest valid state of one aircraft, how long ago it was heard (wall s), and whether
    its liveliness token is still on the bus."""

    msg: StateMessage
    age_s: float
    alive: bool


def _extra(msg: StateMessage, *names: str):
    """An optional field appended to schema 1 by a newer sender (None when this one lacks it)."""
    for name in names:
        value = getattr(msg, name, None)
        if value is not None:
            return value
    return None


def mode_of(msg: StateMessage) -> str:
    """What the table's mode column shows. Schema 1 carries no mode number, only whether someone
    else has the vehicle out of GUIDED (``pilot_override``); a ``mode`` field, if a sender appends
    one, wins."""
    mode = _extra(msg, "mode")
    if isinstance(mode, str) and mode:
        return mode
    return "not GUIDED" if _extra(msg, "pilot_override") else "GUIDED"


def _finite_or_none(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def _circles(observed: dict[int, Observed]) -> dict[int, tuple[tuple[float, float], float]]:
    """Circle of curvature (centre, radius) of every heard leader that is turning."""
    leaders = [o.msg for o in observed.values() if o.msg.role == "leader"]
    if not leaders:
        return {}
    centre, radius = curvature_circle(
        [(m.x_m, m.y_m) for m in leaders],
        [m.gamma_rad for m in leaders],
        [m.speed_mps for m in leaders],
        [m.turn_rate_radps for m in leaders],
    )
    return {m.id: ((float(c[0]), float(c[1])), float(r)) for m, c, r in zip(leaders, centre, radius) if np.isfinite(r)}


def alerts_of(msg: StateMessage, stale: bool, facts: ScenarioFacts | None) -> list[str]:
    """Alerts of one aircraft, in the order the page shows them."""
    out = []
    if stale:
        out.append("stale")
    mode = _extra(msg, "mode")
    if _extra(msg, "failsafe") or (isinstance(mode, str) and mode.upper() in FAILSAFE_MODES):
        out.append("failsafe")
    if _extra(msg, "pilot_override", "override"):
        out.append("pilot override")
    fence = facts.fence if facts is not None else None
    if fence is not None:
        alt = msg.alt_m - facts.origin_alt_m
        if (
            (fence.radius_m is not None and math.hypot(msg.x_m, msg.y_m) > fence.radius_m)
            or (fence.alt_min_m is not None and alt < fence.alt_min_m)
            or (fence.alt_max_m is not None and alt > fence.alt_max_m)
        ):
            out.append("fence")
    if msg.role == "follower" and msg.hops is None:
        out.append("no path")
    return out


def build_view(observed: dict[int, Observed], facts: ScenarioFacts | None, stale_after_s: float) -> dict:
    """The page's model of the swarm (JSON-ready). ``observed``: latest state per aircraft id."""
    circles = _circles(observed)
    if facts is not None:
        target, target_source = facts.target_m, "scenario"
    else:
        target = estimate_target([c for c, _ in circles.values()]) if circles else None
        target_source = "estimated"

    def omega_of(leader_id: int | None) -> float | None:
        if leader_id is None:
            return None
        if facts is not None and (w := facts.leader_omega(leader_id)) is not None:
            return w
        leader = observed.get(leader_id)
        if leader is not None and abs(leader.msg.turn_rate_radps) >= MIN_TURN_RATE_RADPS:
            return leader.msg.turn_rate_radps
        return None

    orbits = []
    if facts is not None and target is not None:
        for leader_id, (radius, direction) in sorted(facts.orbits.items()):
            orbits.append({"leader": leader_id, "x": target[0], "y": target[1], "r": radius, "direction": direction})
    else:
        for leader_id, ((cx, cy), radius) in sorted(circles.items()):
            direction = 1 if observed[leader_id].msg.turn_rate_radps > 0 else -1
            orbits.append({"leader": leader_id, "x": cx, "y": cy, "r": radius, "direction": direction})

    rows = []
    for aircraft_id in sorted(observed):
        o = observed[aircraft_id]
        m = o.msg
        stale = (not o.alive) or o.age_s > stale_after_s
        if m.role == "leader":
            omega = omega_of(m.id) if facts is not None else None
            radius_expected = facts.orbits[m.id][0] if facts is not None and m.id in facts.orbits else None
        else:
            omega = omega_of(m.root_leader)
            speed = facts.speed_mps.get(m.id, m.speed_mps) if facts is not None else m.speed_mps
            radius_expected = None if omega is None else speed / abs(omega)
        radius = None if target is None else math.hypot(m.x_m - target[0], m.y_m - target[1])
        error = None if radius is None or radius_expected is None else radius - radius_expected
        rows.append(
            {
                "id": m.id,
                "role": m.role,
                "mode": mode_of(m),
                "autopilot": _extra(m, "autopilot") or "",
                "out_neighbour": m.out_neighbour,
                "root_leader": m.root_leader,
                "hops": m.hops,
                "x": m.x_m,
                "y": m.y_m,
                "lat": m.lat_deg,
                "lon": m.lon_deg,
                "alt": m.alt_m,
                "gamma": m.gamma_rad,
                "speed": m.speed_mps,
                "time_s": m.time_s,
                "turn_rate": m.turn_rate_radps,
                "turn_rate_expected": _finite_or_none(omega),
                "radius": _finite_or_none(radius),
                "radius_expected": _finite_or_none(radius_expected),
                "radius_error": _finite_or_none(error),
                "last_heard_s": o.age_s,
                "alive": o.alive,
                "stale": stale,
                "alerts": alerts_of(m, stale, facts),
            }
        )
    heard = {r["id"] for r in rows}
    missing = sorted(set(facts.roles) - heard) if facts is not None else []
    return {
        "scenario": None if facts is None else facts.name,
        "target": None if target is None else {"x": target[0], "y": target[1], "source": target_source},
        "orbits": orbits,
        "aircraft": rows,
        "not_heard": [{"id": i, "role": facts.roles[i]} for i in missing],
        "fence_radius_m": None if facts is None or facts.fence is None else facts.fence.radius_m,
        "stale_after_s": stale_after_s,
    }
