"""`mission check --tune --refine`: among each follower's certified gain pairs, the one that
settles soonest when the plan is flown through the batch kernel, one graph level at a time.

The certificate ranks pairs by their linear decay, but a follower far from its orbit, or one whose
orbit rate sits near its turn limit, spends its join saturated, where the linearisation says
nothing. So the designer's candidates (all certified: roll lag, damping, margins) are flown: the
followers one hop from a leader first (each candidate set is one scenario of one kernel call),
then the next level behind the pairs just chosen. Proof by flight, not only by eigenvalue.
"""

import math

from mission.plan.design import PlanDesign, certified_candidates, edge_context, redesigned

CANDIDATES = 8
# Candidates are ranked by when they settle; a 0.05 s step ranks them as a 0.01 s one does on the
# built-in (the same pairs chosen) at a fifth of the cost: about a second at `mission swarm`'s start.
# (`mission swarm` and the sweep's designed arm refine at this step; `mission check` at the run's.)
REFINE_DT_S = 0.05


def refine_by_flight(design: PlanDesign, backend: str, duration_s: float, dt_s: float) -> PlanDesign:
    from mission.sim.run import simulate_many  # numba loads only when a check runs

    plan = design.plan
    # a designed edge's follower reaches a leader, so its hops is set; None sorts last if not
    levels = sorted({plan.vehicle(vid).hops for vid in design.edges}, key=lambda h: (h is None, h or 0))
    for level in levels:
        members = [vid for vid in design.edges if design.plan.vehicle(vid).hops == level]
        edges = {e.follower: e for e in design.plan.edges()}
        options = {}
        for vid in members:
            ctx = edge_context(design.plan, edges[vid], backend)
            current = (design.edges[vid].c1, design.edges[vid].c2)
            options[vid] = [current] + [c for c in certified_candidates(ctx, CANDIDATES) if c != current]
        width = max(len(o) for o in options.values())
        trials = [
            redesigned(design, {vid: o[min(k, len(o) - 1)] for vid, o in options.items()}, backend).plan
            for k in range(width)
        ]
        summaries = simulate_many(trials, duration_s, dt_s)
        chosen = {}
        for vid, o in options.items():
            times = []
            for s in summaries[: len(o)]:
                v = next(v for v in s["vehicles"] if v["id"] == vid)
                times.append(math.inf if v["t_converged"] is None or not v["converged"] else v["t_converged"])
            chosen[vid] = o[min(range(len(o)), key=lambda k: (times[k], k))]
        design = redesigned(design, chosen, backend)
    return design
