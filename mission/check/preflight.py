"""Pre-flight findings for a plan (SPEC §5 `mission check`). Pure: returns findings, prints nothing.

Checks: the communication graph and Assumption 1; leader feasibility (CC arc rate and orbit
rate inside the leader's limits); Theorem 3's u_min < omega_root < u_max for every follower;
local stability of every follower edge under the chosen gains (3-state linearisation that
keeps r_ij); a suggested (C1, C2) that makes every edge stable; and the ``[safety]`` fence and
separation (``mission.check.fence``).
"""

from dataclasses import dataclass, field

from mission.guidance.cc_path import direction_feasibility
from mission.guidance.stability import edge_stability
from mission.plan import Plan
from mission.plan.gains import suggest_gains

OK, WARN, FAIL, INFO = "ok", "warn", "fail", "info"


@dataclass(frozen=True)
class Finding:
    status: str  # ok | warn | fail | info
    check: str  # graph | assumption1 | leader | saturation | stability | gains | fence | separation
    message: str
    vehicle: int | None = None
    data: dict = field(default_factory=dict)

    def line(self) -> str:
        who = f" vehicle {self.vehicle}" if self.vehicle is not None else ""
        return f"{self.status.upper():4} {self.check}{who}: {self.message}"


def run_checks(plan: Plan) -> list[Finding]:
    out: list[Finding] = []
    out += _graph(plan)
    out += _leaders(plan)
    out += _saturation(plan)
    out += _stability(plan)
    from mission.check.fence import safety_checks  # it builds on this module's Finding

    out += safety_checks(plan)
    from mission.check.airframe import airframe_checks  # likewise

    out += airframe_checks(plan.scenario)
    return out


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


def _leaders(plan):
    sc = plan.scenario
    tx, ty = sc.world.target_m
    out = []
    for vp in plan.vehicles:
        if vp.role != "leader":
            continue
        spec = sc.vehicle(vp.id)
        lo, hi = spec.turn_rate_limits
        feas = direction_feasibility(*spec.position_m, spec.gamma_rad, spec.speed_mps, tx, ty, vp.orbit_radius, lo, hi)
        arc, omega, ok, util = feas[vp.orbit_direction]
        name = "CCW" if vp.orbit_direction > 0 else "CW"
        data = {
            "orbit_radius": vp.orbit_radius,
            "direction": name.lower(),
            "arc_rate": arc,
            "orbit_rate": omega,
            "limits": [lo, hi],
            "radius_source": vp.radius_source,
        }
        desc = (
            f"orbit R = {vp.orbit_radius:.2f} m ({vp.radius_source}), {name} "
            f"({vp.direction_source}): CC arc {arc:+.3f} rad/s, orbit {omega:+.3f} rad/s, "
            f"limits [{lo:+.3f}, {hi:+.3f}]"
        )
        if ok:
            out.append(Finding(OK, "leader", desc, vp.id, data))
        else:
            other = feas[-vp.orbit_direction]
            hint = (
                f"; the {'CW' if vp.orbit_direction > 0 else 'CCW'} orbit would need arc {other[0]:+.3f}, "
                f"orbit {other[1]:+.3f}" + (" (feasible: set orbit_direction)" if other[2] else " (also infeasible)")
            )
            if vp.direction_source == "auto" and not other[2]:
                hint = "; no orbit direction is feasible: change orbit_radius or the start"
            out.append(Finding(FAIL, "leader", desc + " — outside the limits" + hint, vp.id, data))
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
    suggestion = suggest_gains(edges)
    if suggestion is not None:
        c1, c2, decay = suggestion
        status = INFO if decay > 0 else FAIL
        msg = (
            f"suggested C1 = {c1:g}, C2 = {c2:g}: every edge stable, slowest decays at {decay:.3f} 1/s"
            if decay > 0
            else "no gains on the search grid make every edge stable"
        )
        out.append(Finding(status, "gains", msg, None, {"c1": c1, "c2": c2, "slowest_decay": decay}))
    return out
