"""What the autopilot will do on its own, read from its own parameters: if the agent dies, if
the ground station's link is lost, if the RC link is lost (docs/reference/arduplane.md has
ArduPlane's rules and their sources). Pure functions of (VehicleFacts, plan, id): no I/O.

NO-GO where the outcome is unsafe:
- the agent dies: ArduPlane's 3 s GUIDED timeout flies the GUIDED target, which the agent sets
  by DO_REPOSITION to its planned orbit about the target (:func:`mission.agent.safehold.hold_orbit`).
  No-go when it cannot be set (no planned orbit, not ArduPilot), when that orbit leaves the
  fence (ArduPlane refuses a destination outside it), when the airframe cannot hold its radius,
  or when another aircraft's hold orbit is within ``min_vertical_separation`` (radius and
  altitude both);
- GCS or RC lost: when the action is RTL, every aircraft circles home: no-go when this one's
  RTL circle leaves the fence or its RTL altitude is within ``min_vertical_separation`` of
  another aircraft's layer (their RTL_ALTITUDE is their scenario altitude, as ``mission vehicle``
  sets it from ``[safety]``).
"""

from __future__ import annotations

import math

from mission.agent.safehold import HoldOrbit, hold_orbit
from mission.preflight.facts import VehicleFacts
from vehicles.arduplane import (
    DEFAULT_GCS_SYSID,
    FENCE_ALT_MAX_BIT,
    FENCE_ALT_MIN_BIT,
    FENCE_CIRCLE_BIT,
    FS_GCS_OFF,
    FS_LONG_ACTIONS,
    FS_SHORT_ACTIONS,
    GUIDED,
    long_failsafe_mode,
    short_failsafe_mode,
)
from vehicles.limits import G_MPS2
from vehicles.mavlink_profile import MODE_NAMES, MODES, SETPOINT_TIMEOUT_S

MAV_AUTOPILOT_ARDUPILOTMEGA = 3
HOLDABLE_MARGIN = 1.25  # the autopilot's loiter needs this much more than the tightest turn
CONTINGENCY_PARAMS = (
    "WP_LOITER_RAD", "RTL_RADIUS", "RTL_ALTITUDE", "FS_GCS_ENABL", "SYSID_MYGCS", "THR_FAILSAFE",
    "FS_SHORT_ACTN", "FS_SHORT_TIMEOUT",
)  # fmt: skip


def contingency_checks(vehicle: VehicleFacts, plan, vehicle_id: int, check_type) -> list:
    """The three contingency lines (``check_type`` is :class:`mission.preflight.checks.Check`)."""
    return [
        check_agent_lost(vehicle, plan, vehicle_id, check_type),
        check_gcs_lost(vehicle, plan, vehicle_id, check_type),
        check_rc_lost(vehicle, plan, vehicle_id, check_type),
    ]


# --- if the agent dies ---------------------------------------------------------------------------
def check_agent_lost(vehicle: VehicleFacts, plan, vehicle_id: int, Check):
    timeout = f"{SETPOINT_TIMEOUT_S:g} s"
    expected = "the agent's DO_REPOSITION orbit about the target, inside the fence, holdable, separated"
    if vehicle.autopilot != MAV_AUTOPILOT_ARDUPILOTMEGA:
        return Check("agent lost", False, "not ArduPilot: no GUIDED target the agent can set", expected)
    orbit = hold_orbit(plan, vehicle_id)
    if orbit is None:
        radius = abs(vehicle.params.get("WP_LOITER_RAD", 60.0))
        found = (
            f"GUIDED target not set by the agent: after {timeout} it loiters where GUIDED was entered ({radius:g} m)"
        )
        return Check("agent lost", False, found, expected)
    found = f"after {timeout} without setpoints: loiter at its GUIDED target, {orbit.describe()}"
    problems = _orbit_problems(vehicle, plan, vehicle_id, orbit)
    if problems:
        found += "; " + "; ".join(problems)
    return Check("agent lost", not problems, found, expected)


def _orbit_problems(vehicle: VehicleFacts, plan, vehicle_id: int, orbit: HoldOrbit) -> list[str]:
    out = []
    p = vehicle.params
    far = math.hypot(*orbit.centre_m) + orbit.radius_m
    if _fence_on(p, FENCE_CIRCLE_BIT) and far > p["FENCE_RADIUS"]:
        out.append(f"the orbit reaches {far:.0f} m from home > FENCE_RADIUS {p['FENCE_RADIUS']:g} m (refused)")
    if _fence_on(p, FENCE_ALT_MAX_BIT) and orbit.altitude_m > p["FENCE_ALT_MAX"]:
        out.append(f"{orbit.altitude_m:g} m > FENCE_ALT_MAX {p['FENCE_ALT_MAX']:g} m (refused)")
    if _fence_on(p, FENCE_ALT_MIN_BIT) and orbit.altitude_m < p["FENCE_ALT_MIN"]:
        out.append(f"{orbit.altitude_m:g} m < FENCE_ALT_MIN {p['FENCE_ALT_MIN']:g} m (refused)")
    spec = plan.scenario.vehicle(vehicle_id)
    left, right = spec.bank_limits_deg
    bank = math.radians(left if orbit.ccw else right)
    tightest = HOLDABLE_MARGIN * spec.speed_mps**2 / (G_MPS2 * math.tan(bank))
    if orbit.radius_m < tightest:
        out.append(
            f"{orbit.radius_m:.0f} m is tighter than it can hold ({tightest:.0f} m at {math.degrees(bank):g} deg)"
        )
    minimum = getattr(plan.scenario.safety, "min_vertical_separation", None)
    if minimum is not None:
        for other in plan.scenario.ids:
            theirs = hold_orbit(plan, other) if other != vehicle_id else None
            if theirs is None:
                continue
            if abs(theirs.radius_m - orbit.radius_m) < minimum and abs(theirs.altitude_m - orbit.altitude_m) < minimum:
                out.append(
                    f"aircraft {other}'s hold orbit ({theirs.radius_m:.0f} m at {theirs.altitude_m:g} m) is within "
                    f"min_vertical_separation {minimum:g} m"
                )
    return out


# --- if the GCS or the RC link is lost ----------------------------------------------------------
def check_gcs_lost(vehicle: VehicleFacts, plan, vehicle_id: int, Check):
    p = vehicle.params
    expected = "an outcome that keeps it inside the fence and separated"
    if "FS_GCS_ENABL" not in p:
        return Check("GCS lost", False, _missing(vehicle, "FS_GCS_ENABL"), expected)
    if round(p["FS_GCS_ENABL"]) == FS_GCS_OFF:
        return Check("GCS lost", True, "FS_GCS_ENABL 0: no GCS failsafe; it keeps flying as before", expected)
    gcs = round(p.get("SYSID_MYGCS", DEFAULT_GCS_SYSID))
    timeout = p.get("FS_LONG_TIMEOUT")
    head = f"FS_GCS_ENABL {p['FS_GCS_ENABL']:g}: {timeout:g} s without heartbeats from system {gcs}"
    return _long_outcome(vehicle, plan, vehicle_id, head, Check, expected, "GCS lost")


def check_rc_lost(vehicle: VehicleFacts, plan, vehicle_id: int, Check):
    p = vehicle.params
    expected = "an outcome that keeps it inside the fence and separated"
    if "THR_FAILSAFE" not in p:
        return Check("RC lost", False, _missing(vehicle, "THR_FAILSAFE"), expected)
    if round(p["THR_FAILSAFE"]) == 0:
        return Check("RC lost", True, "THR_FAILSAFE 0: no RC failsafe; it keeps flying as before", expected)
    short = round(p.get("FS_SHORT_ACTN", 0))
    new = short_failsafe_mode(GUIDED, short)
    short_text = "stays in GUIDED" if new is None else f"switches to {MODE_NAMES[new]}"
    head = (
        f"after FS_SHORT_TIMEOUT {p.get('FS_SHORT_TIMEOUT', 1.5):g} s FS_SHORT_ACTN {short} "
        f"({FS_SHORT_ACTIONS.get(short, '?')}): {short_text}; after FS_LONG_TIMEOUT {p.get('FS_LONG_TIMEOUT', 5):g} s"
    )
    return _long_outcome(vehicle, plan, vehicle_id, head, Check, expected, "RC lost")


def _long_outcome(vehicle: VehicleFacts, plan, vehicle_id: int, head: str, Check, expected: str, item: str):
    p = vehicle.params
    if "FS_LONG_ACTN" not in p:
        return Check(item, False, f"{head}: {_missing(vehicle, 'FS_LONG_ACTN')}", expected)
    action = round(p["FS_LONG_ACTN"])
    new = long_failsafe_mode(GUIDED, action)
    name = FS_LONG_ACTIONS.get(action, "?")
    if new is None:
        return Check(item, True, f"{head}: FS_LONG_ACTN {action} ({name}): keeps its GUIDED hold orbit", expected)
    if new != MODES["RTL"]:
        return Check(item, True, f"{head}: FS_LONG_ACTN {action} ({name}): {MODE_NAMES[new]}", expected)
    problems, rtl = _rtl_problems(vehicle, plan, vehicle_id)
    found = f"{head}: FS_LONG_ACTN {action} (RTL): {rtl}"
    if problems:
        found += "; " + "; ".join(problems)
    return Check(item, not problems, found, expected)


def _rtl_problems(vehicle: VehicleFacts, plan, vehicle_id: int) -> tuple[list[str], str]:
    p = vehicle.params
    spec = plan.scenario.vehicle(vehicle_id)
    radius = abs(p.get("RTL_RADIUS", 0.0)) or abs(p.get("WP_LOITER_RAD", 60.0))
    alt = p.get("RTL_ALTITUDE", -1.0)
    alt_m = spec.altitude_m if alt < 0 else alt
    text = f"circles home at {radius:g} m, {alt_m:g} m above home" + (" (its present altitude)" if alt < 0 else "")
    out = []
    if _fence_on(p, FENCE_CIRCLE_BIT) and radius > p["FENCE_RADIUS"]:
        out.append(f"RTL circle {radius:g} m > FENCE_RADIUS {p['FENCE_RADIUS']:g} m")
    minimum = getattr(plan.scenario.safety, "min_vertical_separation", None)
    if minimum is not None:
        close = [o.id for o in plan.scenario.vehicles if o.id != vehicle_id and abs(o.altitude_m - alt_m) < minimum]
        if close:
            out.append(
                f"RTL altitude within min_vertical_separation {minimum:g} m of aircraft {close}'s layer "
                "(every aircraft circles home): RTL_ALTITUDE should be its own layer"
            )
    return out, text


def _fence_on(p: dict, bit: int) -> bool:
    return round(p.get("FENCE_ENABLE", 0)) == 1 and round(p.get("FENCE_TYPE", 0)) & bit != 0


def _missing(vehicle: VehicleFacts, name: str) -> str:
    return f"not read ({vehicle.note})" if vehicle.note else f"no {name} parameter"
