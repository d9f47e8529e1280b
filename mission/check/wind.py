"""`mission check` in wind: each aircraft against the design wind, per wind mode (docs/guides/wind.md).

Each aircraft on the side its orbit turns to, by :func:`mission.plan.wind_feasibility.wind_side`
(the same numbers the plan's "auto" orbit direction is chosen by):

- ground mode (the ground-frame law): the still-air limits and radii hold unchanged (the other
  checks), plus the airspeed range against ``v_i -+ design_speed`` and the airspeed rate the
  ground-speed hold asks for on the orbit, and, with ``[wind] turbulence``, the range's headroom
  beyond that for the gusts (WARN under 2 sigma_u, FAIL under 1);
- air mode (the paper's law on air data): ``R_min = (V + w)^2 / (g tan(bank_side))`` against
  each aircraft's radius.

An "auto" leader whose tree can hold neither direction in the design wind gets one refusal
naming, per direction, each aircraft that cannot, its side and the radius or airspeed it needs.

The gains against the lap forcing: by analysis in air mode (the edge certificate's margin covers
the forcing, the `aircraft` lines), exact in ground mode (the ground track is the paper's model,
no forcing), and, whenever the design wind is not zero, by a batch of runs from
:data:`mission.check.wind_flight.DIRECTIONS` wind directions (the `wind-flight` lines).
"""

from mission.check.finding import FAIL, INFO, OK, WARN, Finding
from mission.plan import Plan
from mission.plan.wind_feasibility import design_turbulence, design_wind, tree_wind_sides, wind_side


def wind_checks(plan: Plan, batch_certified: bool | None = None) -> list[Finding]:
    """``batch_certified``: whether the batch of runs from every wind direction converged (None:
    not flown), for the line that says how the gains were certified against the lap forcing."""
    sc = plan.scenario
    if sc.wind is None:
        return []
    w = design_wind(sc)
    mode = sc.guidance.wind_mode
    out = _no_direction(plan, w, mode)
    for spec, vp in zip(sc.vehicles, plan.vehicles):
        if vp.omega_root is None or vp.radius_expected is None:
            continue
        s = 1 if vp.omega_root > 0 else -1
        verdict = wind_side(spec, s, abs(vp.omega_root), w, mode, design_turbulence(sc))
        where = f"{'CCW' if s > 0 else 'CW'} orbit of {vp.radius_expected:.0f} m in a {w:g} m/s design wind"
        status = FAIL if not verdict.ok else WARN if verdict.warn else OK
        out.append(Finding(status, "wind", f"{where}: {verdict.why}", vp.id, verdict.data))
    return out + [Finding(INFO, "wind", _gains_note(mode, w, batch_certified))]


def _gains_note(mode: str, w: float, batch: bool | None) -> str:
    if mode == "ground":
        how = "gains: by analysis, the ground-frame law makes the ground track the paper's model (no lap forcing)"
    else:
        how = "gains: by analysis, the edge certificate's margin covers the once-per-lap forcing (the aircraft lines)"
    if batch is None:
        return how + ("" if w > 0 else "; the design wind is 0 m/s")
    verdict = "every aircraft converged" if batch else "NOT every aircraft converged (the wind-flight lines)"
    return f"{how}; and by a batch of runs from 8 wind directions at {w:g} m/s: {verdict}"


def _no_direction(plan: Plan, w: float, mode: str) -> list[Finding]:
    """A refusal per "auto" leader whose tree can hold neither orbit direction in the design wind."""
    if w <= 0:
        return []
    sc = plan.scenario
    out = []
    for spec, vp in zip(sc.vehicles, plan.vehicles):
        if vp.role != "leader" or vp.direction_source != "auto" or vp.omega_root is None:
            continue
        tree = [s for s, p in zip(sc.vehicles, plan.vehicles) if p.root_leader == vp.id]
        tree = [spec] + [s for s in tree if s.id != spec.id]
        bad = {d: [x for x in tree_wind_sides(tree, d, abs(vp.omega_root), w, mode) if not x.ok] for d in (1, -1)}
        if bad[1] and bad[-1]:
            parts = [
                f"{'CCW' if d > 0 else 'CW'}: " + "; ".join(f"vehicle {x.vehicle} {x.why}" for x in bad[d])
                for d in (1, -1)
            ]
            msg = (
                f"orbit direction auto: neither direction can be held in the {w:g} m/s design wind "
                f"({mode} mode): {' | '.join(parts)}"
            )
            data = {"wind": w, "mode": mode, "ccw": [x.data for x in bad[1]], "cw": [x.data for x in bad[-1]]}
            out.append(Finding(FAIL, "wind", msg, vp.id, data))
    return out
