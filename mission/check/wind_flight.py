"""The gains certified against the lap forcing by flight: the plan flown in the design wind from
every direction through the batch kernel, one kernel call for all of them.

The analysis (the edge certificate's lap-forcing margin in air mode; exactness of the ground-frame
law in ground mode) is linear and per edge. What a wind does to a saturated join, or to a chain
of followers each passing its neighbour's once-per-lap swing on, is a global question, so
`mission check` also flies it: the design wind from ``DIRECTIONS`` directions evenly spaced from
the scenario's own, steady (the forcing is the steady wind's; the scenario's turbulence is in the
main flight line) in the scenario's wind mode, each aircraft judged by `mission sim`'s rule (the
1% band over the last 10% of the run). A follower that converges in every direction is
certified by flight; one that does not fails, naming the directions.
"""

import dataclasses

from mission.check.finding import Finding
from mission.check.flight import Flown, Verdict, flight_lines, fly_many
from mission.plan import Plan, VehiclePlan
from mission.plan.wind_feasibility import design_wind

DIRECTIONS = 8


def wind_directions(plan: Plan) -> list[float]:
    """The ``DIRECTIONS`` directions flown, degrees it blows from, starting at the scenario's."""
    base = plan.scenario.wind.from_deg if plan.scenario.wind is not None else 0.0
    return [(base + 360.0 * k / DIRECTIONS) % 360.0 for k in range(DIRECTIONS)]


def fly_wind_directions(plan: Plan, duration_s: float, dt_s: float) -> dict[float, dict[int, Flown]]:
    """{from_deg: {id: Flown}} for the plan in the design wind from every direction ({} in still air)."""
    sc = plan.scenario
    w = design_wind(sc)
    if sc.wind is None or w <= 0:
        return {}
    dirs = wind_directions(plan)
    # the plan is the same in every direction: it depends on the wind only through the design
    # speed ("auto" orbit direction), which is the same in all of them
    plans = [
        dataclasses.replace(plan, scenario=dataclasses.replace(sc, wind=dataclasses.replace(sc.wind, speed_mps=w, from_deg=d, turbulence="none")))
        for d in dirs
    ]  # fmt: skip
    return dict(zip(dirs, fly_many(plans, duration_s, dt_s), strict=True))


def wind_flight_findings(plan: Plan, flown: dict[float, dict[int, Flown]], duration_s: float) -> list[Finding]:
    """One line per aircraft: converged from every direction, or the directions it did not."""
    if not flown:
        return []
    w = design_wind(plan.scenario)

    def judge(vp: VehiclePlan) -> Verdict:
        if vp.omega_root is None:
            return None
        runs = {d: f[vp.id] for d, f in flown.items()}
        missed = [d for d, f in runs.items() if not f.converged]
        data = {
            "wind": w,
            "directions": list(runs),
            "t_converged": [f.t_converged for f in runs.values()],
            "missed": missed,
        }
        if not missed:
            slow_dir = max(runs, key=lambda d: runs[d].t_converged or 0.0)
            msg = (
                f"flown in the {w:g} m/s design wind from {len(runs)} directions: converged in every one, "
                f"the slowest at t = {runs[slow_dir].t_converged:.1f} s (from {slow_dir:.0f} deg)"
            )
            return True, msg, data
        where = ", ".join(f"{d:.0f}" for d in missed)
        ends = ", ".join("-" if runs[d].radius_final is None else f"{runs[d].radius_final:.0f} m" for d in missed)
        msg = (
            f"flown in the {w:g} m/s design wind from {len(runs)} directions: not converged within the "
            f"{duration_s:g} s run with the wind from {where} deg (ends {ends} from the target, expected "
            f"{vp.radius_expected:.0f} m): its gains are not certified against this wind by flight"
        )
        return False, msg, data

    return flight_lines(plan, "wind-flight", judge)


def batch_converged(flown: dict[float, dict[int, Flown]]) -> bool | None:
    """Whether every aircraft converged in every direction (None: not flown)."""
    if not flown:
        return None
    return all(f.converged for runs in flown.values() for f in runs.values())
