"""What the monitor page shows, computed from the latest state of each aircraft: pure, no I/O.

``build_view`` turns the latest state messages (and, when a scenario is given, what was planned
from it) into one JSON-ready dict: the target, each leader's orbit, and a row per aircraft with
its expected radius and turn rate, the errors against them and its alerts. Expectations come from
the scenario when it is given (docs/reference/summary.md: ``radius_expected`` is R for a leader and
``v_i/|omega_root|`` for a follower; ``turn_rate_expected`` is ``omega_root``), else from what the
messages carry (the root leader's own turn rate, the leaders' circles of curvature for the
target). Frames: ENU metres, radians, rad/s (+ = left); ages in wall seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mission.bus import StateMessage
from mission.monitor import alerts as A
from mission.monitor.colours import aircraft_colour
from mission.monitor.geometry import MIN_TURN_RATE_RADPS, curvature_circle, estimate_target

FAILSAFE_MODES = A.FAILSAFE_MODES  # importable from here as before


@dataclass(frozen=True)
class Fence:
    """The scenario's geofence (``[safety]``, docs/reference/scenario.md); altitudes in m above the origin, None = unset."""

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
    min_vertical_separation_m: float | None = None  # [safety]; None: alerts.SEPARATION_V_M
    wind: dict | None = None  # [wind]: speed_mps, from_deg (where it comes from), turbulence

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
    tx, ty = scenario.world.target_m
    return ScenarioFacts(
        name=scenario.name,
        target_m=(float(tx), float(ty)),
        origin_alt_m=float(scenario.world.origin.alt_m),
        roles={v.id: v.role for v in scenario.vehicles},
        speed_mps={v.id: float(v.speed_mps) for v in scenario.vehicles},
        orbits={
            v.id: (float(v.orbit_radius), int(v.orbit_direction))
            for v in plan.vehicles
            if v.role == "leader" and v.orbit_radius is not None and v.orbit_direction is not None
        },
        fence=None if fence == Fence() else fence,
        min_vertical_separation_m=safety.min_vertical_separation,
        wind=None
        if scenario.wind is None
        else {
            "speed_mps": float(scenario.wind.speed_mps),
            "from_deg": float(scenario.wind.from_deg),
            "turbulence": scenario.wind.turbulence,
        },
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


def alerts_of(
    msg: StateMessage,
    stale: bool,
    facts: ScenarioFacts | None,
    *,
    radius_error: float | None = None,
    radius_expected: float | None = None,
    stale_ids: frozenset[int] | set[int] = frozenset(),
    heard_ids: frozenset[int] | set[int] | None = None,
    separation: tuple[int, float] | None = None,
    raised: frozenset[str] | set[str] = frozenset(),
) -> list[A.Alert]:
    """Alerts of one aircraft, in the order the page shows them (worst first). ``raised``: the
    kinds it had in the previous view (the off-radius hysteresis). Thresholds: ``alerts``."""
    out = [A.Alert("stale", "bad", "stale: not heard")] if stale else []
    mode = _extra(msg, "mode")
    out += A.mode_alerts(mode if isinstance(mode, str) else None, bool(_extra(msg, "failsafe")),
                         bool(_extra(msg, "pilot_override", "override")))  # fmt: skip
    fence = facts.fence if facts is not None else None
    limits = None if fence is None else A.FenceLimits(fence.radius_m, fence.alt_min_m, fence.alt_max_m)
    origin_alt = facts.origin_alt_m if facts is not None else 0.0
    heard = {msg.id} | set(stale_ids) if heard_ids is None else heard_ids
    for alert in (
        A.fence_alert(msg.x_m, msg.y_m, msg.alt_m - origin_alt, limits),
        A.separation_alert(separation),
        A.neighbour_alert(msg.role, msg.out_neighbour, msg.hops, set(stale_ids), set(heard)),
        A.off_radius_alert(radius_error, radius_expected, "off radius" in raised),
    ):
        if alert is not None:
            out.append(alert)
    return out


def _separations(observed: dict[int, Observed], facts: ScenarioFacts | None) -> dict[int, tuple[int, float]]:
    ids = sorted(observed)
    msgs = [observed[i].msg for i in ids]
    vertical = facts.min_vertical_separation_m if facts is not None else None
    return A.separation_pairs(ids, [(m.x_m, m.y_m) for m in msgs], [m.alt_m for m in msgs], vertical)


def _orbits(observed, facts, target, circles) -> list[dict]:
    """Each leader's orbit: planned about the target with a scenario, else its circle of curvature."""
    orbits = []
    if facts is not None and target is not None:
        for leader_id, (radius, direction) in sorted(facts.orbits.items()):
            orbits.append({"leader": leader_id, "x": target[0], "y": target[1], "r": radius, "direction": direction,
                           "colour": aircraft_colour(leader_id)})  # fmt: skip
    else:
        for leader_id, ((cx, cy), radius) in sorted(circles.items()):
            direction = 1 if observed[leader_id].msg.turn_rate_radps > 0 else -1
            orbits.append({"leader": leader_id, "x": cx, "y": cy, "r": radius, "direction": direction,
                           "colour": aircraft_colour(leader_id)})  # fmt: skip
    return orbits


def _row(o: Observed, stale: bool, omega, radius, radius_expected, error, alerts) -> dict:
    """One aircraft's row of the table (JSON-ready)."""
    m = o.msg
    return {
        "id": m.id,
        "role": m.role,
        "colour": aircraft_colour(m.id),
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
        "alerts": [a.as_json() for a in alerts],
    }


def build_view(
    observed: dict[int, Observed],
    facts: ScenarioFacts | None,
    stale_after_s: float,
    raised: dict[int, frozenset[str]] | None = None,
) -> dict:
    """The page's model of the swarm (JSON-ready). ``observed``: latest state per aircraft id;
    ``raised``: each aircraft's alert kinds in the previous view (for hysteresis)."""
    circles = _circles(observed)
    stale_ids = {i for i, o in observed.items() if (not o.alive) or o.age_s > stale_after_s}
    separations = _separations({i: o for i, o in observed.items() if i not in stale_ids}, facts)
    target: tuple[float, float] | None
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

    orbits = _orbits(observed, facts, target, circles)
    rows = []
    for aircraft_id in sorted(observed):
        o = observed[aircraft_id]
        m = o.msg
        stale = aircraft_id in stale_ids
        if m.role == "leader":
            omega = omega_of(m.id) if facts is not None else None
            radius_expected = facts.orbits[m.id][0] if facts is not None and m.id in facts.orbits else None
        else:
            omega = omega_of(m.root_leader)
            speed = facts.speed_mps.get(m.id, m.speed_mps) if facts is not None else m.speed_mps
            radius_expected = None if omega is None else speed / abs(omega)
        radius = None if target is None else math.hypot(m.x_m - target[0], m.y_m - target[1])
        error = None if radius is None or radius_expected is None else radius - radius_expected
        alerts = alerts_of(
            m, stale, facts, radius_error=_finite_or_none(error), radius_expected=_finite_or_none(radius_expected),
            stale_ids=stale_ids, heard_ids=set(observed), separation=separations.get(aircraft_id),
            raised=(raised or {}).get(aircraft_id, frozenset()),
        )  # fmt: skip
        rows.append(_row(o, stale, omega, radius, radius_expected, error, alerts))
    heard = {r["id"] for r in rows}
    missing = sorted(set(facts.roles) - heard) if facts is not None else []
    return {
        "scenario": None if facts is None else facts.name,
        "target": None if target is None else {"x": target[0], "y": target[1], "source": target_source},
        "orbits": orbits,
        "aircraft": rows,
        "not_heard": [] if facts is None else [{"id": i, "role": facts.roles[i]} for i in missing],
        "fence_radius_m": None if facts is None or facts.fence is None else facts.fence.radius_m,
        "wind": None if facts is None else facts.wind,
        "origin_alt_m": None if facts is None else facts.origin_alt_m,
        "vehicle_time_s": max((r["time_s"] for r in rows if not r["stale"]), default=None),
        "stale_after_s": stale_after_s,
    }
