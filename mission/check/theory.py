"""What the paper's theory assumes, checked for one plan. Pure: returns findings, prints nothing.

Checks: the communication graph and Assumption 1; Theorem 3's u_min < omega_root < u_max for
every follower; local stability of every follower edge under the chosen gains (3-state
linearisation that keeps r_ij, which the paper's proof drops); and a suggested (C1, C2) that
makes every edge stable. The leaders' lines come from ``mission.check.leader`` (the law that
flies), the ``[safety]`` lines from ``mission.check.fence``; ``mission.check.certify`` runs
them all.
"""

from mission.check.finding import FAIL, INFO, OK, WARN, Finding
from mission.guidance.stability import edge_stability
from mission.plan import Plan
from mission.plan.gains import suggest_gains, worst_decay


def theory_findings(plan: Plan) -> list[Finding]:
    """The graph and Assumption 1, Theorem 3 per follower, edge stability and gains."""
    return _graph(plan) + _saturation(plan) + _stability(plan)


def _graph(plan):
    sc = plan.scenario
    edges = ", ".join(f"{v.id}->{v.out_neighbour}" for v in plan.vehicles if v.out_neighbour is not None)
    out = [Finding(INFO, "graph", f'rule "{sc.guidance.graph}": {edges or "no edges"}')]
    if not plan.no_path:
        out.append(Finding(OK, "assumption1", "every follower has a directed path to a leader"))
    for vid, why in plan.no_path:
        out.append(Finding(FAIL, "assumption1", f"no path to a leader: {why}", vid))
    if plan.no_path and sc.guidance.graph == "nearest":
        out.append(
            Finding(
                INFO,
                "assumption1",
                'graph = "nearest-connected" builds a graph in which every follower that '
                "senses a connected vehicle reaches a leader",
            )
        )
    return out


def _saturation(plan):
    out = []
    for vp in plan.vehicles:
        if vp.role != "follower" or vp.omega_root is None:
            continue
        lo, hi = plan.scenario.vehicle(vp.id).turn_rate_limits
        w = vp.omega_root
        msg = f"u_min {lo:+.3f} < omega_root {w:+.3f} (leader {vp.root_leader}) < u_max {hi:+.3f}"
        if lo < w < hi:
            out.append(Finding(OK, "saturation", msg, vp.id))
        else:
            out.append(
                Finding(
                    FAIL,
                    "saturation",
                    msg.replace("<", "not <", 1) + " — Theorem 3 fails: it can stay saturated forever",
                    vp.id,
                )
            )
    return out


def _stability(plan):
    out = []
    edges = plan.edges()
    for e in edges:
        st = edge_stability(e.speed_follower, e.speed_neighbour, e.omega, plan.c1, plan.c2)
        m = st["max_real"]
        k = e.speed_follower / e.speed_neighbour
        data = {
            "neighbour": e.neighbour,
            "max_real": m,
            "k": k,
            "c1_over_omega": plan.c1 / abs(e.omega),
            "c2_over_omega": plan.c2 / abs(e.omega),
            "equilibria": st["n_equilibria"],
        }
        head = (
            f"edge {e.follower}->{e.neighbour}: max Re(lambda) = {m:+.4f} 1/s "
            f"(k = v_i/v_j = {k:.2f}, C1/|w| = {plan.c1 / abs(e.omega):.2f}, C2/|w| = {plan.c2 / abs(e.omega):.2f})"
        )
        if st["n_equilibria"] == 0:
            out.append(
                Finding(
                    FAIL,
                    "stability",
                    f"edge {e.follower}->{e.neighbour}: no equilibrium for these gains (the follower cannot lock on)",
                    e.follower,
                    data,
                )
            )
        elif m < 0:
            out.append(Finding(OK, "stability", head, e.follower, data))
        else:
            out.append(
                Finding(FAIL, "stability", head + " — unstable: it will oscillate, not converge", e.follower, data)
            )
    source = "given in the scenario" if plan.gains_source == "scenario" else "not given: chosen by the stack"
    out.append(Finding(INFO, "gains", f"C1 = {plan.c1:g}, C2 = {plan.c2:g} ({source})"))
    # The plan already searched the grid when it chose the gains itself: do not search it twice.
    if plan.gains_source == "certified" and edges:
        suggestion = (plan.c1, plan.c2, worst_decay(edges, plan.c1, plan.c2))
    else:
        suggestion = suggest_gains(edges)
    if suggestion is not None:
        c1, c2, decay = suggestion
        # Not a failure of its own: if the gains flown are unstable, their edges already fail above.
        status = INFO if decay > 0 else WARN
        msg = (
            f"suggested C1 = {c1:g}, C2 = {c2:g}: every edge stable, slowest decays at {decay:.3f} 1/s"
            if decay > 0
            else "no gains on the search grid make every edge stable"
        )
        out.append(Finding(status, "gains", msg, None, {"c1": c1, "c2": c2, "slowest_decay": decay}))
    return out
