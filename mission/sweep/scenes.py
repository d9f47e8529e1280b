"""Perturbed copies of a scenario's start states (seeded), planned once per scene.

The graph, the leaders' orbits and every expected radius and rate depend on where the aircraft
start, not on the gains, so each scene is planned once and the gains are swapped in later.
"""

import dataclasses
import math

import numpy as np

from mission.guidance.angles import wrap
from mission.guidance.cc_path import direction_feasibility
from mission.plan import Plan, build_plan
from mission.scenario import Scenario
from mission.sim.wind_scenes import with_wind

# Gains only matter to build_plan when the scenario omits them (it then searches for certified
# ones, ~0.5 s per scene); the sweep sets its own, so any fixed pair does here.
_PLACEHOLDER_GAINS = (1.0, 1.0)


def scene_rng(seed: int, index: int) -> np.random.Generator:
    """Scene ``index``'s own stream: scene k is the same whatever the number of scenes."""
    return np.random.default_rng([seed, index])


def perturb(scenario: Scenario, rng: np.random.Generator, spread_m: float, heading_spread_rad: float) -> Scenario:
    """Each vehicle moved uniformly within a disc of radius ``spread_m`` (m, ENU) and turned by
    a uniform angle in ``[-heading_spread_rad, +heading_spread_rad]``."""
    vehicles = []
    for v in scenario.vehicles:
        r = spread_m * math.sqrt(rng.uniform())
        theta = rng.uniform(-math.pi, math.pi)
        dgamma = rng.uniform(-heading_spread_rad, heading_spread_rad)
        x, y = v.position_m
        vehicles.append(
            dataclasses.replace(
                v,
                position_m=(x + r * math.cos(theta), y + r * math.sin(theta)),
                gamma_rad=float(wrap(v.gamma_rad + dgamma)),
            )
        )
    return dataclasses.replace(scenario, vehicles=tuple(vehicles))


def unflyable_reason(plan: Plan) -> str | None:
    """Why no gains could make this scene converge (graph, leader or Theorem 3), or None."""
    if plan.no_path:
        vid, why = plan.no_path[0]
        return f"Assumption 1: follower {vid}: {why}"
    sc = plan.scenario
    tx, ty = sc.world.target_m
    for vp in plan.vehicles:
        spec = sc.vehicle(vp.id)
        lo, hi = spec.turn_rate_limits
        if vp.role == "leader":
            feas = direction_feasibility(
                *spec.position_m, spec.gamma_rad, spec.speed_mps, tx, ty, vp.orbit_radius, lo, hi
            )
            if not feas[vp.orbit_direction][2]:
                return f"leader {vp.id}: orbit outside its turn limits"
        elif vp.omega_root is not None and not lo < vp.omega_root < hi:
            return f"follower {vp.id}: omega_root outside its turn limits (Theorem 3)"
    return None


def perturbed_scenes(
    scenario: Scenario, n_scenes: int, seed: int, spread_m: float, heading_spread_rad: float, wind=None
) -> tuple[list[tuple[int, Plan]], list[tuple[int, str]]]:
    """Plan ``n_scenes`` perturbed scenes. Returns (flyable: [(scene index, plan)], dropped:
    [(scene index, reason)]); scenes no gains could fix are dropped, not counted as failures.
    ``wind`` (m/s, N directions): scene k flies in that wind from ``360 (k mod N) / N`` degrees
    (the scenario's turbulence, seed and mode kept; `mission sweep --wind`)."""
    c1, c2 = _PLACEHOLDER_GAINS
    base = dataclasses.replace(scenario, guidance=dataclasses.replace(scenario.guidance, c1=c1, c2=c2))
    flyable, dropped = [], []
    for k in range(n_scenes):
        scene = perturb(base, scene_rng(seed, k), spread_m, heading_spread_rad)
        if wind is not None:
            speed, directions = wind
            w = scenario.wind
            scene = with_wind(scene, speed, 360.0 * (k % directions) / directions,
                              w.turbulence if w else "none", w.seed + k if w else 1)  # fmt: skip
        plan = build_plan(scene)
        why = unflyable_reason(plan)
        if why is None:
            flyable.append((k, plan))
        else:
            dropped.append((k, why))
    return flyable, dropped
