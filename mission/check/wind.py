"""`mission check` in wind: each aircraft against the design wind, per wind mode (docs/guides/wind.md).

- ground mode (the ground-frame law): the still-air limits and radii hold unchanged (the other
  checks), plus the airspeed range against ``v_i -+ design_speed`` and the airspeed rate the
  ground-speed hold asks for on the orbit, ``V_g u sin(crab)`` at its largest over a lap: the
  crab's sine peaks at ``w / v_i`` (course at ``acos(w / v_i)`` from the wind), so ``|omega| w``,
  against the hold's rate limit;
- air mode (the paper's law on air data): the smallest orbit on the side the orbit turns to,
  ``R_min = (V + w)^2 / (g tan(bank_side))``, against each aircraft's radius.

The gains: in ground mode the ground track obeys the paper's model exactly, so the still-air
certificate (the stability check) covers the wind by analysis; in air mode the lap forcing is not
certified (the flight line flies the scenario's wind from its one direction).
"""

import math

from mission.check.finding import FAIL, INFO, OK, Finding
from mission.guidance.wind import AIRSPEED_RATE_MAX
from mission.plan import Plan
from vehicles.limits import G_MPS2


def wind_checks(plan: Plan) -> list[Finding]:
    sc = plan.scenario
    if sc.wind is None:
        return []
    w = sc.wind.design_speed_mps
    mode = sc.guidance.wind_mode
    out = []
    for spec, vp in zip(sc.vehicles, plan.vehicles):
        if vp.omega_root is None or vp.radius_expected is None:
            continue
        side = "left" if vp.omega_root > 0 else "right"
        bank = spec.bank_limits_deg[0 if side == "left" else 1]
        v, r = spec.speed_mps, vp.radius_expected
        where = f"{'CCW' if side == 'left' else 'CW'} orbit of {r:.0f} m in a {w:g} m/s design wind"
        if mode == "ground":
            out += _ground(spec, vp.id, v, abs(vp.omega_root), w, where)
        else:
            r_min = (v + w) ** 2 / (G_MPS2 * math.tan(math.radians(bank)))
            data = {"r_min": r_min, "radius": r, "side": side, "wind": w}
            if r_min > r:
                msg = f"{where}: needs a radius of at least {r_min:.0f} m on its {side} side ({bank:g} deg bank) in air mode"
                out.append(Finding(FAIL, "wind", msg, vp.id, data))
            else:
                out.append(Finding(OK, "wind", f"{where}: smallest air-mode orbit {r_min:.0f} m", vp.id, data))
    note = ("gains: the ground-frame law makes the ground track the paper's model, so the still-air certificate holds"
            if mode == "ground" else "gains: not certified against the once-per-lap forcing of air mode in wind")  # fmt: skip
    return out + [Finding(INFO, "wind", note)]


def _ground(spec, vid: int, v: float, omega: float, w: float, where: str) -> list[Finding]:
    lo, hi = spec.airspeed_bounds
    data = {"airspeed_needed": [v - w, v + w], "airspeed_range": [lo, hi], "wind": w}
    if v - w <= 0 or lo > v - w + 1e-9 or hi < v + w - 1e-9:
        msg = f"{where}: the ground-speed hold needs airspeed {max(v - w, 0):.1f}..{v + w:.1f} m/s, airspeed_range is [{lo:g}, {hi:g}]"
        return [Finding(FAIL, "wind", msg, vid, data)]
    rate = omega * w  # v |omega| * max sin(crab) = v |omega| * w / v
    data["airspeed_rate"] = rate
    if rate > AIRSPEED_RATE_MAX:
        msg = f"{where}: the hold would ask {rate:.2f} m/s^2 of airspeed change, more than {AIRSPEED_RATE_MAX:g}"
        return [Finding(FAIL, "wind", msg, vid, data)]
    msg = f"{where}: airspeed {v - w:.1f}..{v + w:.1f} m/s within [{lo:g}, {hi:g}], at most {rate:.2f} m/s^2"
    return [Finding(OK, "wind", msg, vid, data)]
