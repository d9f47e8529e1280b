"""Design each follower's gains, and optionally its out-neighbour, from the edge certificate.

Per edge, the gains are searched on a log grid of ``C/|omega|`` (stability depends on gains only
relative to the orbit rate) for the largest certified decay (:mod:`mission.plan.certificate`:
roll lag, damping, saturation margin, lap forcing); among pairs within ``NEAR_BEST`` of it the
gentlest wins (smallest C1 + C2: least saturation, most margin). The certificate is vectorised
over the grid, so an edge costs milliseconds and twenty aircraft well under a second.

The graph rule ``fastest-certified`` grows the communication tree from the leaders like
:func:`mission.guidance.graph.nearest_connected_graph`, but each step attaches the unconnected
follower whose best certified edge to a connected vehicle it senses is fastest (a widest-path
tree): every follower still reaches a leader, and the slowest certified edge is as fast as any
tree allows. Candidates are each follower's ``CANDIDATES`` nearest sensed vehicles.
"""

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from mission.plan.certificate import EdgeCertificate, certify_edge, certify_grid, edge_context, lap_forcing
from mission.plan.gains import Edge

if TYPE_CHECKING:
    from mission.plan.plan import Plan

RELATIVE_GAINS = np.geomspace(0.1, 30.0, 20)  # C / |omega|
NEAR_BEST = 0.98  # within 2% of the best decay: take the gentlest pair
CANDIDATES = 5
# The graph rule weighs edges with JSBSim's roll lag, the slower airframe, whatever the backend:
# every agent builds the same plan from the same file, so the rule cannot depend on a flag.
GRAPH_AIRFRAME = "jsbsim"
SEARCH_GRID = 361  # points on Lemma 2's family per gain pair (roots are Newton-polished)


@dataclass(frozen=True)
class EdgeDesign:
    c1: float
    c2: float
    certificate: EdgeCertificate


def design_edge(ctx, relative=RELATIVE_GAINS) -> EdgeDesign | None:
    """The certified pair of largest decay for one edge (None if no pair on the grid certifies)."""
    w = abs(ctx.edge.omega)
    c1, c2 = (a.ravel() * w for a in np.meshgrid(relative, relative, indexing="ij"))
    batch, _, ok = certify_grid(ctx, c1, c2, grid=SEARCH_GRID)
    if not ok.any():
        return None
    decay = np.where(ok, batch.decay, -np.inf)
    near = ok & (decay >= NEAR_BEST * decay.max())
    pick = int(np.flatnonzero(near)[np.argmin((c1 + c2)[near])])
    a, b = round(float(c1[pick]), 4), round(float(c2[pick]), 4)
    cert = certify_edge(ctx, a, b)  # on the fine grid: the certificate `mission check` prints
    return EdgeDesign(a, b, cert) if cert.certified else None


def certified_candidates(ctx, count: int) -> list[tuple[float, float]]:
    """Up to ``count`` certified pairs, fastest decay first, among those within half the best
    (the flight refinement's choices: the linear decay does not rank the saturated join)."""
    w = abs(ctx.edge.omega)
    c1, c2 = (a.ravel() * w for a in np.meshgrid(RELATIVE_GAINS, RELATIVE_GAINS, indexing="ij"))
    batch, _, ok = certify_grid(ctx, c1, c2, grid=SEARCH_GRID)
    if not ok.any():
        return []
    decay = np.where(ok, batch.decay, -np.inf)
    good = np.flatnonzero(ok & (decay >= 0.5 * decay.max()))
    good = good[np.argsort(-decay[good], kind="stable")]
    step = max(1, len(good) // count)  # spread over the set, not the top corner of one ridge
    return [(round(float(c1[i]), 4), round(float(c2[i]), 4)) for i in good[::step][:count]]


@dataclass(frozen=True)
class PlanDesign:
    plan: "Plan"  # the Plan with the designed gains (and graph) in it
    edges: dict[int, EdgeDesign]  # follower id -> its design
    undesigned: tuple[int, ...]  # followers with no certified pair: they keep the uniform pair
    settle_s: dict[int, float]  # follower id -> expected settle (its chain's edges, summed)


def design_plan(plan, backend: str) -> PlanDesign:
    """Gains per follower edge of ``plan`` (its graph as built), upstream first."""
    designs: dict[int, EdgeDesign] = {}
    passed: dict[int, float] = {}  # follower id -> the lap forcing it passes on, rad/s
    order = sorted(plan.edges(), key=lambda e: plan.vehicle(e.follower).hops or 0)
    for e in order:
        ctx = edge_context(plan, e, backend, _upstream(plan, e.neighbour, passed))
        d = design_edge(ctx)
        if d is not None:
            designs[e.follower] = d
            passed[e.follower] = d.certificate.forcing_demand
    own = {vid for vid, *_ in plan.vehicle_gains if plan.gains_source_of(vid) == "scenario"}
    gains = tuple((vid, d.c1, d.c2, "designed") for vid, d in designs.items() if vid not in own)
    kept = tuple(g for g in plan.vehicle_gains if g[0] in own)
    designed = replace(plan, vehicle_gains=tuple(sorted(kept + gains)))
    undesigned = tuple(e.follower for e in order if e.follower not in designs)
    return PlanDesign(designed, designs, undesigned, _settle(designed, designs))


def redesigned(design: PlanDesign, gains: dict[int, tuple[float, float]], backend: str) -> PlanDesign:
    """``design`` with some followers' gains replaced (each still certified: they come from
    :func:`certified_candidates`), certificates and expected settle times recomputed."""
    plan = design.plan
    vg = tuple((vid, *gains[vid], src) if vid in gains else (vid, a, b, src) for vid, a, b, src in plan.vehicle_gains)
    plan = replace(plan, vehicle_gains=vg)
    edges = dict(design.edges)
    passed: dict[int, float] = {}
    for e in sorted(plan.edges(), key=lambda e: plan.vehicle(e.follower).hops or 0):
        ctx = edge_context(plan, e, backend, _upstream(plan, e.neighbour, passed))
        if e.follower in edges:
            c1, c2 = plan.gains_of(e.follower)
            edges[e.follower] = EdgeDesign(c1, c2, certify_edge(ctx, c1, c2))
            passed[e.follower] = edges[e.follower].certificate.forcing_demand
    return PlanDesign(plan, edges, design.undesigned, _settle(plan, edges))


def _upstream(plan, neighbour: int, passed: dict[int, float]) -> float:
    if plan.vehicle(neighbour).role == "leader":
        return lap_forcing(plan, neighbour)
    return passed.get(neighbour, 0.0)


def _settle(plan, designs) -> dict[int, float]:
    """Expected settle per follower: its edge's 1% time after its neighbour's (a chain adds up)."""
    out: dict[int, float] = {}

    def settle(vid):
        vp = plan.vehicle(vid)
        if vp.role == "leader" or vid not in designs:
            return 0.0 if vp.role == "leader" else math.inf
        if vid not in out:
            out[vid] = designs[vid].certificate.settle_s + settle(vp.out_neighbour)
        return out[vid]

    for vid in designs:
        settle(vid)
    return out


def fastest_certified_graph(scenario, pos, is_leader, can_sense, fixed, omega_of, backend):
    """``out`` (index array, -1 for leaders and the unreachable): the widest-path tree.

    ``omega_of(k)``: the orbit rate of leader index ``k`` (the plan's, from its radius and
    direction). Edges are weighed by their best certified decay (``-inf`` when none certifies).
    """
    specs = scenario.vehicles
    n = len(specs)
    dist = np.hypot(*(pos[:, None, :] - pos[None, :, :]).transpose(2, 0, 1))
    out = np.full(n, -1, dtype=np.int64)
    root = np.where(is_leader, np.arange(n), -1)
    cache: dict[tuple[int, int, int], float] = {}

    def weight(i, j):
        key = (i, j, int(root[j]))
        if key not in cache:
            e = Edge(specs[i].id, specs[j].id, specs[i].speed_mps, specs[j].speed_mps, omega_of(int(root[j])))
            # ranking candidates only: half the grid's points per axis (the tree's edges are then
            # designed on the full grid by design_plan)
            d = design_edge(_bare_context(scenario, e, backend), RELATIVE_GAINS[::2])
            cache[key] = d.certificate.decay if d is not None else -math.inf
        return cache[key]

    pending = [i for i in range(n) if not is_leader[i]]
    while pending:
        best = None
        for i in pending:
            if fixed[i] >= 0:
                options = [int(fixed[i])] if root[fixed[i]] >= 0 else []
            else:
                sensed = [j for j in np.argsort(dist[i], kind="stable") if can_sense[i, j] and j != i]
                options = [j for j in sensed[:CANDIDATES] if root[j] >= 0] or [j for j in sensed if root[j] >= 0][:1]
            for j in options:
                cand = (weight(i, j), -dist[i, j], -i, -j)
                if best is None or cand > best[0]:
                    best = (cand, i, j)
        if best is None:
            break  # the rest sense nobody connected: Assumption 1 fails for them (reported)
        _, i, j = best
        out[i], root[i] = j, root[j]
        pending.remove(i)
    return out


def _bare_context(scenario, edge, backend):
    """An edge's context from the scenario alone (the graph is not built yet: no lap forcing)."""
    from mission.plan.certificate import EdgeContext
    from mission.plan.roll_lag import roll_lag_s

    spec = scenario.vehicle(edge.follower)
    return EdgeContext(edge, roll_lag_s(spec, backend, scenario.guidance.rate_hz), *spec.turn_rate_limits)
