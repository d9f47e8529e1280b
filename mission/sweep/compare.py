"""`mission sweep --compare-designed`: one uniform pair against per-edge designed gains, flown
over the same perturbed scenes through the batch kernel (docs/guides/guidance.md#per-follower-gains).

Each scene is planned once under the scenario's graph rule and flown with the uniform pair (the
scenario's ``[guidance]`` pair, or the one the stack certifies for the unperturbed scenario, as
`mission swarm` would fly); the designed arm is the scene designed as `mission check --tune`
would with ``--refine`` (under ``graph`` if given), so both arms start from identical states. Pure but for the
kernel: returns a dict, prints nothing.
"""

import dataclasses
import math
import time

import numpy as np

from mission.check.refine import REFINE_DT_S, refine_by_flight
from mission.plan import build_plan
from mission.plan.design import design_plan
from mission.scenario import Scenario
from mission.sim.run import simulate_many
from mission.sim.wind_scenes import with_wind
from mission.sweep.grid import SweepError
from mission.sweep.scenes import perturb, scene_rng


def compare_designed(
    scenario: Scenario,
    n_scenes: int,
    duration_s: float,
    dt_s: float,
    seed: int = 0,
    spread_m: float = 10.0,
    heading_spread_rad: float = math.pi,
    airframe: str = "mock",
    graph: str | None = None,
    wind: tuple[float, int] | None = None,
    refine: bool = True,
) -> dict:
    """``wind`` (m/s, N directions): scene k flies in that wind from ``360 (k mod N) / N`` degrees,
    as in `mission sweep --wind` (the scenario's turbulence, seed and wind mode kept).
    ``refine``: the designed arm's certified candidates flown, as `mission check --tune --refine`."""
    nominal = build_plan(scenario)
    c1, c2 = nominal.c1, nominal.c2
    uniform_sc = dataclasses.replace(scenario, guidance=dataclasses.replace(scenario.guidance, c1=c1, c2=c2))
    designed_sc = uniform_sc
    if graph is not None:
        designed_sc = dataclasses.replace(uniform_sc, guidance=dataclasses.replace(uniform_sc.guidance, graph=graph))
    uniform, designed, dropped, design_s = [], [], [], []
    for k in range(n_scenes):
        rng_state = scene_rng(seed, k)
        moved = perturb(uniform_sc, rng_state, spread_m, heading_spread_rad)
        if wind is not None:
            w = scenario.wind
            moved = with_wind(moved, wind[0], 360.0 * (k % wind[1]) / wind[1],
                              w.turbulence if w else "none", w.seed + k if w else 1)  # fmt: skip
        u = dataclasses.replace(build_plan(moved), vehicle_gains=())
        d_plan = build_plan(dataclasses.replace(moved, guidance=designed_sc.guidance)) if graph else u
        why = _unflyable(u) or _unflyable(d_plan)
        if why is not None:
            dropped.append({"scene": k, "reason": why})
            continue
        t0 = time.perf_counter()
        design = design_plan(d_plan, airframe)
        if refine:  # as `mission check --tune --refine` (and `mission swarm`) would
            design = refine_by_flight(design, airframe, duration_s, max(dt_s, REFINE_DT_S))
        d = design.plan
        design_s.append(time.perf_counter() - t0)
        uniform.append((k, u))
        designed.append((k, d))
    if not uniform:
        raise SweepError(
            f"{scenario.source}: none of the {n_scenes} perturbed scenes is flyable; try a smaller --spread"
        )
    flown = simulate_many([p for _, p in uniform] + [p for _, p in designed], duration_s, dt_s)
    n = len(uniform)
    return {
        "scenario": scenario.name,
        "mode": "compare-designed",
        "duration": duration_s,
        "seed": seed,
        "airframe": airframe,
        "refined": refine,
        "wind": None if wind is None else {"speed": wind[0], "directions": wind[1]},
        "graph": {"uniform": scenario.guidance.graph, "designed": graph or scenario.guidance.graph},
        "scenes": {"requested": n_scenes, "flown": n, "dropped": dropped},
        "design_s": {"median": float(np.median(design_s)), "max": float(np.max(design_s))},
        "uniform": _arm({"c1": c1, "c2": c2, "source": nominal.gains_source}, uniform, flown[:n]),
        "designed": _arm({"source": "designed per scene and edge"}, designed, flown[n:]),
    }


def _unflyable(plan) -> str | None:
    """Assumption 1 or Theorem 3 broken: no gains can fix that scene. (A leader whose CC arc does
    not fit still joins by its vector field, as `mission check` says: such scenes are flown.)"""
    if plan.no_path:
        vid, why = plan.no_path[0]
        return f"Assumption 1: follower {vid}: {why}"
    for vp in plan.vehicles:
        lo, hi = plan.scenario.vehicle(vp.id).turn_rate_limits
        if vp.role == "follower" and vp.omega_root is not None and not lo < vp.omega_root < hi:
            return f"follower {vp.id}: omega_root outside its turn limits (Theorem 3)"
    return None


def _arm(gains: dict, plans, summaries) -> dict:
    """Fraction converged, the distribution of the slowest follower's settle time, the worst band
    (largest final radial error, % of the expected radius) and each follower's settle times."""
    converged = [bool(s["converged"]) for s in summaries]
    settle = [max(v["t_converged"] for v in s["vehicles"]) for s, ok in zip(summaries, converged) if ok]
    worst_band = 0.0
    per_vehicle: dict[str, list] = {}
    for s in summaries:
        for v in s["vehicles"]:
            if v["radius_expected"] and v["radius_final"] is not None:
                err = abs(v["radius_final"] - v["radius_expected"]) / v["radius_expected"]
                worst_band = max(worst_band, 100.0 * err)
            if v["role"] == "follower":
                per_vehicle.setdefault(str(v["id"]), []).append(v["t_converged"])
    return {
        "gains": gains,
        "converged_fraction": float(np.mean(converged)),
        "settle_s": _distribution(settle),
        "worst_band_pct": round(worst_band, 3),
        "per_vehicle_t_converged": per_vehicle,
        "per_scene": [
            {"scene": k, "converged": ok, "gains": p.gains_summary()} for (k, p), ok in zip(plans, converged)
        ],
    }


def _distribution(values) -> dict:
    if not values:
        return {"n": 0, "median": None, "p95": None, "max": None}
    a = np.asarray(values, dtype=float)
    return {
        "n": int(a.size),
        "median": round(float(np.median(a)), 2),
        "p95": round(float(np.percentile(a, 95)), 2),
        "max": round(float(a.max()), 2),
    }


def compare_table(result: dict) -> str:
    sc = result["scenes"]
    rows = [
        f"{result['scenario']}: uniform vs designed gains over {sc['flown']} perturbed scenes "
        f"({len(sc['dropped'])} dropped), {result['duration']:g} s, seed {result['seed']}, "
        f"roll lag: {result['airframe']}, graph {result['graph']['uniform']} / {result['graph']['designed']}"
        + (
            f", wind {result['wind']['speed']:g} m/s from {result['wind']['directions']} directions"
            if result["wind"]
            else ""
        ),
        f"{'arm':<10} {'converged':>9} {'median s':>9} {'p95 s':>8} {'max s':>8} {'worst band %':>13}",
    ]
    for arm in ("uniform", "designed"):
        a = result[arm]
        s = a["settle_s"]

        def cell(x):
            return "-" if x is None else f"{x:.1f}"

        rows.append(
            f"{arm:<10} {a['converged_fraction']:>9.2f} {cell(s['median']):>9} {cell(s['p95']):>8} "
            f"{cell(s['max']):>8} {a['worst_band_pct']:>13.2f}"
        )
    u = result["uniform"]["gains"]
    rows.append(
        f"uniform pair C1 = {u['c1']:g}, C2 = {u['c2']:g} ({u['source']}); design took "
        f"{1e3 * result['design_s']['median']:.0f} ms per scene (median)"
    )
    return "\n".join(rows)
