"""Everything decided before flight, from a scenario: who follows whom, which leader each
vehicle ends up synchronised with, each leader's orbit, expected radii and rates, and gains.

Pure: no I/O. ``build_plan`` never raises for a broken graph (the pre-flight check reports it);
``require_flyable`` is what ``sim``/``swarm`` call to refuse such a scenario.
"""

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from mission.errors import GraphError
from mission.guidance.cc_path import direction_feasibility
from mission.guidance.graph import (
    NO_NEIGHBOUR,
    explain_no_path,
    hops_to_leader,
    nearest_connected_graph,
    nearest_graph,
    sensing_matrix,
)
from mission.guidance.radii import proposition1_radius
from mission.plan.gains import Edge, suggest_gains
from mission.plan.wind_feasibility import design_wind, tree_wind_sides
from mission.scenario.model import Scenario


@dataclass(frozen=True)
class VehiclePlan:
    id: int
    role: str
    out_neighbour: int | None
    root_leader: int | None
    hops: int | None
    omega_root: float | None  # rad/s, + left
    radius_expected: float | None  # m
    # leaders only:
    orbit_radius: float | None = None
    orbit_direction: int | None = None  # +1 CCW, -1 CW
    radius_source: str | None = None  # "scenario" | "proposition 1"
    direction_source: str | None = None  # "scenario" | "auto"
    arc_rate: float | None = None  # CC first-arc turn rate at t = 0 (rad/s)


@dataclass(frozen=True)
class Plan:
    scenario: Scenario
    vehicles: tuple[VehiclePlan, ...]
    c1: float
    c2: float
    gains_source: str  # "scenario" | "certified" | "unused" (every follower has its own pair)
    can_sense: np.ndarray  # (N, N) bool in scenario order
    no_path: tuple[tuple[int, str], ...]  # (follower id, reason) for Assumption 1 failures
    # Per-follower gains that replace the uniform (c1, c2): (id, c1, c2, source), source
    # "scenario" (the vehicle's ``gains``) or "designed" (mission.plan.design). Empty: uniform.
    vehicle_gains: tuple[tuple[int, float, float, str], ...] = ()

    def vehicle(self, vehicle_id: int) -> VehiclePlan:
        for v in self.vehicles:
            if v.id == vehicle_id:
                return v
        raise KeyError(vehicle_id)

    def gains_of(self, vehicle_id: int) -> tuple[float, float]:
        """The (C1, C2) that ``vehicle_id`` flies: its own pair if it has one, else the uniform pair."""
        for vid, c1, c2, _ in self.vehicle_gains:
            if vid == vehicle_id:
                return c1, c2
        return self.c1, self.c2

    def gains_source_of(self, vehicle_id: int) -> str:
        for vid, _, _, src in self.vehicle_gains:
            if vid == vehicle_id:
                return src
        return self.gains_source

    def gains_summary(self) -> dict:
        """The summaries' ``gains`` block: the uniform pair, and each follower's own where it has one."""
        out = {"c1": self.c1, "c2": self.c2, "source": self.gains_source}
        if self.vehicle_gains:
            out["per_vehicle"] = {
                str(vid): {"c1": c1, "c2": c2, "source": src} for vid, c1, c2, src in self.vehicle_gains
            }
        return out

    def edges(self) -> list[Edge]:
        out = []
        for v in self.vehicles:
            if v.role == "follower" and v.out_neighbour is not None and v.omega_root is not None:
                out.append(
                    Edge(
                        v.id,
                        v.out_neighbour,
                        self.scenario.vehicle(v.id).speed_mps,
                        self.scenario.vehicle(v.out_neighbour).speed_mps,
                        v.omega_root,
                    )
                )
        return out


def build_plan(scenario: Scenario) -> Plan:
    specs = scenario.vehicles
    ids = [v.id for v in specs]
    index = {vid: k for k, vid in enumerate(ids)}
    pos = np.array([v.position_m for v in specs], dtype=float)
    is_leader = np.array([v.is_leader for v in specs])
    explicit = [None if v.senses is None else [index[j] for j in v.senses] for v in specs]
    can_sense = sensing_matrix(pos, scenario.guidance.sensing_range_m, explicit)
    fixed = np.array([NO_NEIGHBOUR if v.out_neighbour is None else index[v.out_neighbour] for v in specs])

    rule = nearest_graph if scenario.guidance.graph == "nearest" else nearest_connected_graph
    out = rule(pos, is_leader, can_sense, fixed)
    hops, root = hops_to_leader(out, is_leader)
    radii = _leader_radii(scenario, pos, is_leader, can_sense)
    directions = _leader_directions(scenario, radii, root, is_leader)
    if scenario.guidance.graph == "fastest-certified":
        # The leaders' orbits (so the rates each edge is certified at) come from the connected
        # tree; then the tree is regrown edge by certified edge, and the directions re-judged.
        from mission.plan.design import GRAPH_AIRFRAME, fastest_certified_graph

        def omega_of(k):
            return directions[k][0] * specs[k].speed_mps / radii[k][0]

        out = fastest_certified_graph(scenario, pos, is_leader, can_sense, fixed, omega_of, GRAPH_AIRFRAME)
        hops, root = hops_to_leader(out, is_leader)
        directions = _leader_directions(scenario, radii, root, is_leader)

    no_path = []
    for k, v in enumerate(specs):
        if not v.is_leader and hops[k] < 0:
            no_path.append((v.id, _why(k, out, is_leader, can_sense, ids)))

    plans = []
    for k, v in enumerate(specs):
        rk = int(root[k])
        omega = radius_exp = None
        if rk >= 0:
            root_spec = specs[rk]
            s, _, _ = directions[rk]
            omega = s * root_spec.speed_mps / radii[rk][0]
            radius_exp = radii[k][0] if v.is_leader else v.speed_mps / abs(omega)
        common: dict[str, Any] = dict(
            id=v.id,
            role=v.role,
            out_neighbour=None if out[k] < 0 else ids[out[k]],
            root_leader=None if rk < 0 else ids[rk],
            hops=None if hops[k] < 0 else int(hops[k]),
            omega_root=omega,
            radius_expected=radius_exp,
        )
        if v.is_leader:
            s, dsrc, arc = directions[k]
            plans.append(
                VehiclePlan(
                    **common,
                    orbit_radius=radii[k][0],
                    orbit_direction=s,
                    radius_source=radii[k][1],
                    direction_source=dsrc,
                    arc_rate=arc,
                )
            )
        else:
            plans.append(VehiclePlan(**common))

    draft = Plan(scenario, tuple(plans), 0.0, 0.0, "", can_sense, tuple(no_path))
    c1, c2, src, own = _gains(draft)
    return Plan(scenario, tuple(plans), float(c1), float(c2), src, can_sense, tuple(no_path), own)


def _gains(draft: Plan) -> tuple[float, float, str, tuple]:
    """The uniform pair (the scenario's, else certified for the followers without their own),
    its source, and the followers' own pairs from the scenario."""
    scenario = draft.scenario
    g = scenario.guidance
    own = tuple(
        (v.id, float(v.gains[0]), float(v.gains[1]), "scenario")
        for v in scenario.vehicles
        if v.gains is not None and not v.is_leader
    )
    if g.c1 is not None and g.c2 is not None:  # the loader takes both or neither
        return g.c1, g.c2, "scenario", own
    with_own = {vid for vid, *_ in own}
    rest = [e for e in draft.edges() if e.follower not in with_own]
    suggestion = suggest_gains(rest)
    c1, c2 = (suggestion[0], suggestion[1]) if suggestion else (1.0, 0.5)
    # every follower with a leader has its own pair: the uniform one flies nobody
    return c1, c2, "certified" if rest or not with_own else "unused", own


def require_flyable(plan: Plan) -> None:
    """Refuse a plan in which some follower has no path to a leader (Assumption 1)."""
    if plan.no_path:
        details = "; ".join(f"follower {vid}: {why}" for vid, why in plan.no_path)
        graph = plan.scenario.guidance.graph
        if graph == "nearest":
            advice = 'graph = "nearest-connected" avoids this where each follower senses a connected vehicle'
        else:  # already the connected rule: only what the followers can sense can change it
            advice = (
                "each must sense a vehicle that has a path to a leader: raise [guidance] sensing_range, "
                "list one in its 'senses', or move it"
            )
        raise GraphError(
            f'{plan.scenario.source}: Assumption 1 fails under graph = "{graph}": {details} '
            f"(run `mission check`; {advice})"
        )


def _why(k, out, is_leader, can_sense, ids) -> str:
    kind, chain = explain_no_path(k, out, is_leader, can_sense)
    names = [str(ids[c]) for c in chain]
    if kind == "cycle":
        loop = " -> ".join(names + [names[0]])
        label = "a follower 2-cycle" if len(chain) == 2 else f"a follower {len(chain)}-cycle"
        return f"its chain ends in {label} {loop} with no leader"
    if kind == "isolated":
        return f"follower {names[-1]} senses nobody" if len(chain) > 1 else "senses nobody"
    return f"follower {names[-1]} senses nobody with a path to a leader"


def _leader_radii(scenario, pos, is_leader, can_sense):
    """Per index: (radius, source) for leaders, (nan, None) for followers."""
    target = np.asarray(scenario.world.target_m)
    r0 = np.linalg.norm(pos - target, axis=1)
    dist = np.linalg.norm(pos[:, None] - pos[None], axis=-1)
    out = []
    for k, v in enumerate(scenario.vehicles):
        if not v.is_leader:
            out.append((math.nan, None))
        elif v.orbit_radius_m is not None:
            out.append((v.orbit_radius_m, "scenario"))
        else:
            others = [j for j in np.flatnonzero(is_leader & can_sense[k]) if j != k]
            r_out = None
            if others:
                nearest = min(others, key=lambda j: (dist[k, j], j))
                r_out = r0[nearest]
            rule = scenario.leaders
            out.append((float(proposition1_radius(v.id, r0[k], r_out, rule.beta, rule.alpha)), "proposition 1"))
    return out


def _leader_directions(scenario, radii, root, is_leader):
    """Per index: (direction +1/-1, source, CC arc rate) for leaders, (0, None, None) otherwise.

    ``auto`` prefers a direction whose orbit rate is inside the limits of the leader *and* every
    follower rooted at it (u_min < omega < u_max, Theorem 3: no gains can fix it), then one the
    whole tree can hold in the design wind (:mod:`mission.plan.wind_feasibility`), then one whose
    CC arc fits the leader's limits (one that does not still joins, by the vector field), then the
    lowest limit utilisation; ``mission check`` reports when nothing is feasible.
    """
    tx, ty = scenario.world.target_m
    wind = design_wind(scenario)
    out = []
    for k, v in enumerate(scenario.vehicles):
        if not is_leader[k]:
            out.append((0, None, None))
            continue
        R = radii[k][0]
        x, y = v.position_m
        feas = direction_feasibility(x, y, v.gamma_rad, v.speed_mps, tx, ty, R, *v.turn_rate_limits)
        if v.orbit_direction in ("ccw", "cw"):
            s = 1 if v.orbit_direction == "ccw" else -1
            out.append((s, "scenario", feas[s][0]))
            continue
        followers = [scenario.vehicles[j] for j in np.flatnonzero(root == k) if j != k]

        def rank(s):
            arc, omega, arc_ok, util = feas[s]
            # Theorem 3 for the whole tree is hard (no gains fix it); the leader's CC arc is not
            # (a leader whose arc does not fit joins by its vector field), so it ranks after
            orbit_ok = all(f.turn_rate_limits[0] < omega < f.turn_rate_limits[1] for f in (v, *followers))
            windy = wind > 0 and not all(
                w.ok for w in tree_wind_sides([v, *followers], s, abs(omega), wind, scenario.guidance.wind_mode)
            )
            return (not orbit_ok, windy, not arc_ok, util)

        s = min((1, -1), key=rank)
        out.append((s, "auto", feas[s][0]))
    return out
