"""The monitor's alerts: pure functions of what the monitor has heard and what the scenario planned.

Every alert has a kind (a stable name the page styles and the tests match), a level (``"bad"``:
the operator must act or the data cannot be trusted; ``"warn"``: the swarm is not where it should
be) and a text that says why with the numbers. The thresholds are defined here, once:

- ``stale`` (bad): no liveliness token, or no state for ``stale_after_s`` wall seconds;
- ``failsafe`` (bad): a mode the vehicle's failsafe ladder flies (LOITER, RTL, CIRCLE), when the
  sender says its mode (schema 1 carries only ``pilot_override``: see ``pilot override``);
- ``pilot override`` (bad): the vehicle is out of GUIDED (a pilot, a ground station or the
  vehicle's own failsafe took it) and the agent is not steering;
- ``fence`` (bad): outside the scenario's fence circle about the origin or its altitude band;
- ``separation`` (bad): another aircraft closer than ``SEPARATION_H_M`` horizontally while
  closer than the vertical minimum (the scenario's ``min_vertical_separation``, else
  ``SEPARATION_V_M``);
- ``lost neighbour`` (warn): a follower's out-neighbour is stale or was never heard;
- ``no path`` (warn): a follower with no path to a leader;
- ``off radius`` (warn): ``|radius - expected|`` above ``max(OFF_RADIUS_M, OFF_RADIUS_FRAC *
  expected)``; once raised it clears only below ``OFF_RADIUS_CLEAR`` of that, so an aircraft
  settling near the threshold does not flap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# ArduPlane modes in which the vehicle, not the agent, is flying: its failsafe ladder's.
FAILSAFE_MODES = frozenset({"LOITER", "RTL", "CIRCLE"})

OFF_RADIUS_M = 50.0  # a follower 50 m off its expected circle is visibly off it at any orbit size
OFF_RADIUS_FRAC = 0.10  # ... or 10 % of a wide orbit's radius, whichever is larger
OFF_RADIUS_CLEAR = 0.8  # hysteresis: an off-radius alert clears below 80 % of its threshold
SEPARATION_H_M = 50.0  # under 2 s apart at the stack's 25-30 m/s
SEPARATION_V_M = 10.0  # the vertical minimum when the scenario sets none


@dataclass(frozen=True)
class Alert:
    kind: str
    level: str  # "bad" | "warn"
    text: str

    def as_json(self) -> dict:
        return {"kind": self.kind, "level": self.level, "text": self.text}


@dataclass(frozen=True)
class FenceLimits:
    """The fence as the alert needs it; altitudes in m above the origin, None = unset."""

    radius_m: float | None = None
    alt_min_m: float | None = None
    alt_max_m: float | None = None


def fence_alert(x_m: float, y_m: float, alt_above_origin_m: float, fence: FenceLimits | None) -> Alert | None:
    """``fence`` when the aircraft is outside the circle about the origin or the altitude band."""
    if fence is None:
        return None
    out = math.hypot(x_m, y_m)
    if fence.radius_m is not None and out > fence.radius_m:
        return Alert("fence", "bad", f"fence: {out:.0f} m out > {fence.radius_m:.0f} m")
    if fence.alt_min_m is not None and alt_above_origin_m < fence.alt_min_m:
        return Alert("fence", "bad", f"fence: {alt_above_origin_m:.0f} m up < {fence.alt_min_m:.0f} m")
    if fence.alt_max_m is not None and alt_above_origin_m > fence.alt_max_m:
        return Alert("fence", "bad", f"fence: {alt_above_origin_m:.0f} m up > {fence.alt_max_m:.0f} m")
    return None


def off_radius_threshold_m(radius_expected_m: float) -> float:
    return max(OFF_RADIUS_M, OFF_RADIUS_FRAC * abs(radius_expected_m))


def off_radius_alert(radius_error_m: float | None, radius_expected_m: float | None, was_raised: bool) -> Alert | None:
    """``off radius`` with hysteresis: raised above the threshold, kept until below 80 % of it."""
    if radius_error_m is None or radius_expected_m is None or not math.isfinite(radius_error_m):
        return None
    threshold = off_radius_threshold_m(radius_expected_m)
    limit = threshold * OFF_RADIUS_CLEAR if was_raised else threshold
    if abs(radius_error_m) <= limit:
        return None
    return Alert("off radius", "warn", f"off radius {radius_error_m:+.0f} m (> {threshold:.0f})")


def neighbour_alert(role: str, out_neighbour: int | None, hops: int | None, stale_ids: set[int], heard_ids: set[int]):
    """``no path`` for a follower without a path to a leader, ``lost neighbour`` when the aircraft
    it steers from is stale or was never heard."""
    if role != "follower":
        return None
    if hops is None:
        return Alert("no path", "warn", "no path to a leader")
    if out_neighbour is not None and (out_neighbour not in heard_ids or out_neighbour in stale_ids):
        why = "not heard" if out_neighbour not in heard_ids else "stale"
        return Alert("lost neighbour", "warn", f"out-neighbour {out_neighbour} {why}")
    return None


def mode_alerts(mode: str | None, failsafe: bool, pilot_override: bool) -> list[Alert]:
    out = []
    if failsafe or (isinstance(mode, str) and mode.upper() in FAILSAFE_MODES):
        out.append(Alert("failsafe", "bad", f"failsafe{f' ({mode})' if mode else ''}"))
    if pilot_override:
        out.append(Alert("pilot override", "bad", "not GUIDED: pilot, ground station or failsafe"))
    return out


def separation_pairs(ids, xy_m, alt_m, min_vertical_m: float | None = None) -> dict[int, tuple[int, float]]:
    """For each aircraft closer than the separation minima to another: (the nearest such, its
    horizontal distance m). ``ids`` (N,), ``xy_m`` (N, 2), ``alt_m`` (N,)."""
    ids = list(ids)
    if len(ids) < 2:
        return {}
    xy = np.asarray(xy_m, dtype=float).reshape(-1, 2)
    alt = np.asarray(alt_m, dtype=float).reshape(-1)
    vertical_min = SEPARATION_V_M if min_vertical_m is None else min_vertical_m
    d_h = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    d_v = np.abs(alt[:, None] - alt[None, :])
    close = (d_h < SEPARATION_H_M) & (d_v < vertical_min)
    np.fill_diagonal(close, False)
    out = {}
    for i in np.flatnonzero(close.any(axis=1)):
        candidates = np.where(close[i], d_h[i], np.inf)
        j = int(np.argmin(candidates))
        out[ids[i]] = (ids[j], float(d_h[i, j]))
    return out


def separation_alert(pair: tuple[int, float] | None) -> Alert | None:
    if pair is None:
        return None
    other, distance = pair
    return Alert("separation", "bad", f"separation {distance:.0f} m from {other}")
