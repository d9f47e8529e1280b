"""Pre-flight checks of the scenario's ``[safety]`` table (docs/reference/scenario.md#safety): does the planned flight
stay inside the geofence, and are aircraft whose orbits share a radius band vertically separated?

What is checked, in the ENU frame of the scenario origin (= the vehicles' home, the centre of
ArduPlane's circle fence):
- start positions and expected orbits (leaders' R, followers' v_i/|omega_root|, all about the
  target): farthest point ``|target| + radius`` against ``fence_radius``;
- each leader's CC path (docs/guides/guidance.md#leaders-and-the-cc-path): its first arc's farthest point from the
origin;
- every aircraft's altitude against ``fence_alt_min`` < altitude < ``fence_alt_max``;
- separation: two concentric orbits whose radii differ by less than ``min_vertical_separation``
  can bring the aircraft that close horizontally, so those pairs need that much altitude apart.
Followers' join transients are not bounded here (they depend on the whole swarm's dynamics);
``mission sim``'s traces show them. Pure: findings out, nothing printed.
"""

from __future__ import annotations

import math

import numpy as np

from mission.check.finding import FAIL, INFO, OK, Finding
from mission.guidance.cc_path import cc_path
from mission.plan import Plan


def safety_checks(plan: Plan) -> list[Finding]:
    safety = plan.scenario.safety
    out: list[Finding] = []
    if not safety.has_fence and safety.min_vertical_separation is None:
        return [Finding(INFO, "fence", "no [safety] fence or separation in the scenario: not checked")]
    if safety.fence_radius is not None:
        out += _horizontal(plan, safety.fence_radius)
        out.append(
            Finding(
                INFO,
                "fence",
                "followers' join transients are not bounded by this check (they can swing far wider than "
                "their orbit): `mission sim --plot` shows them; leave the fence a margin",
            )
        )
    if safety.fence_alt_min is not None or safety.fence_alt_max is not None:
        out += _altitudes(plan, safety.fence_alt_min, safety.fence_alt_max)
    if safety.min_vertical_separation is not None:
        out += _separation(plan, safety.min_vertical_separation)
    return out


def cc_arc_max_distance(x, y, gamma, target_x, target_y, radius, direction, centre=(0.0, 0.0)) -> float:
    """Farthest distance (m) from ``centre`` along the CC path's first arc from ``(x, y, gamma)``
    to where it joins the orbit (ENU m, heading CCW from east, direction +1 CCW / -1 CW).

    On a circle the farthest point from ``centre`` is the one opposite it through the arc's
    centre; it counts if the flown arc sweeps over it, else the farther end does. A straight
    first leg is a segment: its ends bound it.
    """
    g = cc_path(x, y, gamma, target_x, target_y, radius, direction)
    ox, oy = centre
    ends = max(math.hypot(x - ox, y - oy), math.hypot(float(g["tangent_x"]) - ox, float(g["tangent_y"]) - oy))
    kappa, sweep = float(g["curvature"]), float(g["arc_angle"])
    if not math.isfinite(sweep) or abs(kappa) < 1e-12:
        return ends
    cx, cy, rho = float(g["centre_x"]), float(g["centre_y"]), 1.0 / abs(kappa)
    start = math.atan2(y - cy, x - cx)
    far = math.atan2(cy - oy, cx - ox)  # direction from the fence centre through the arc's centre
    swept = ((far - start) * math.copysign(1.0, kappa)) % (2.0 * math.pi)
    if swept <= sweep:
        return max(ends, math.hypot(cx - ox, cy - oy) + rho)
    return ends


def _horizontal(plan: Plan, fence_m: float) -> list[Finding]:
    sc = plan.scenario
    tx, ty = sc.world.target_m
    target_off = math.hypot(tx, ty)
    out = []
    for vp in plan.vehicles:
        spec = sc.vehicle(vp.id)
        start = math.hypot(*spec.position_m)
        parts = {"start": start}
        if vp.radius_expected is not None:
            parts["orbit"] = target_off + vp.radius_expected
        if vp.role == "leader":
            parts["CC path"] = cc_arc_max_distance(
                *spec.position_m, spec.gamma_rad, tx, ty, vp.orbit_radius, vp.orbit_direction
            )
        worst = max(parts, key=parts.__getitem__)
        data = {"fence_radius": fence_m, **{k.replace(" ", "_"): round(v, 3) for k, v in parts.items()}}
        desc = ", ".join(f"{k} {v:.0f} m" for k, v in parts.items())
        if parts[worst] < fence_m:
            out.append(
                Finding(OK, "fence", f"farthest from the origin: {desc} < fence_radius {fence_m:g} m", vp.id, data)
            )
        else:
            out.append(
                Finding(
                    FAIL,
                    "fence",
                    f"its {worst} reaches {parts[worst]:.0f} m from the origin, outside fence_radius {fence_m:g} m "
                    f"({desc}): the vehicle would breach its fence",
                    vp.id,
                    data,
                )
            )
    return out


def _altitudes(plan: Plan, low: float | None, high: float | None) -> list[Finding]:
    out = []
    lo = -math.inf if low is None else low
    hi = math.inf if high is None else high
    band = f"[{'-' if low is None else f'{low:g}'}, {'-' if high is None else f'{high:g}'}] m"
    for v in plan.scenario.vehicles:
        data = {"altitude": v.altitude_m, "fence_alt_min": low, "fence_alt_max": high}
        if lo < v.altitude_m < hi:
            out.append(
                Finding(OK, "fence", f"altitude {v.altitude_m:g} m inside the altitude fence {band}", v.id, data)
            )
        else:
            side = "at or below fence_alt_min" if v.altitude_m <= lo else "at or above fence_alt_max"
            out.append(Finding(FAIL, "fence", f"altitude {v.altitude_m:g} m is {side} (fence {band})", v.id, data))
    return out


def _separation(plan: Plan, minimum_m: float) -> list[Finding]:
    sc = plan.scenario
    flown = [(vp.id, vp.radius_expected, sc.vehicle(vp.id).altitude_m) for vp in plan.vehicles]
    flown = [f for f in flown if f[1] is not None]
    ids = np.array([f[0] for f in flown])
    radius = np.array([f[1] for f in flown], dtype=float)
    alt = np.array([f[2] for f in flown], dtype=float)
    d_r = np.abs(radius[:, None] - radius[None, :])
    d_h = np.abs(alt[:, None] - alt[None, :])
    out = []
    shared = 0
    for i in range(len(ids)):
        for j in range(i + 1, len(ids)):
            if d_r[i, j] >= minimum_m:
                continue
            shared += 1
            pair = f"aircraft {ids[i]} (R {radius[i]:.1f} m, {alt[i]:g} m) and {ids[j]} (R {radius[j]:.1f} m, {alt[j]:g} m)"
            data = {
                "pair": [int(ids[i]), int(ids[j])],
                "radius_gap": float(d_r[i, j]),
                "altitude_gap": float(d_h[i, j]),
            }
            if d_h[i, j] >= minimum_m:
                out.append(
                    Finding(
                        OK,
                        "separation",
                        f"{pair}: orbits {d_r[i, j]:.1f} m apart, {d_h[i, j]:g} m vertically "
                        f">= min_vertical_separation {minimum_m:g} m",
                        None,
                        data,
                    )
                )
            else:
                out.append(
                    Finding(
                        FAIL,
                        "separation",
                        f"{pair}: orbits only {d_r[i, j]:.1f} m apart and {d_h[i, j]:g} m vertically, "
                        f"< min_vertical_separation {minimum_m:g} m: give them different altitudes",
                        None,
                        data,
                    )
                )
    if shared == 0:
        out.append(Finding(OK, "separation", f"no two orbits within {minimum_m:g} m of each other's radius", None, {}))
    return out
