"""Does each leader reach its orbit under the law it flies? (``mission check``'s leader lines)

The paper's leader flies Lemma 1's circle-circle (CC) path; ours re-plans it every step and,
when the CC arc from where it is needs more turn than its limits allow (or is an absurd
detour), flies a vector field onto the orbit instead until an arc fits again
(``mission.guidance.leader``). So "the CC arc needs -0.455 rad/s" does not mean the leader
cannot join: the vector field may well bring it in. The hybrid law (three phases with
hysteresis, saturated) has no closed-form certificate, but a leader's motion depends on
nobody else, so it is decided exactly by flying it: through the batch kernel that `mission sim`
uses, over the scenario's duration and step, judged by the same 1% band over the last 10% of
the run (``mission.check.flight``). The CC numbers stay in the line, for the paper's sake.

Status: OK when the CC arc fits and the leader joins; INFO when the CC arc does not fit but the
flown law joins anyway; FAIL when the orbit's own rate is outside the limits (no law can hold
that orbit) or the flown leader is not on its orbit by the end of the run.
"""

from mission.check.finding import FAIL, INFO, OK, Finding
from mission.check.flight import Flown
from mission.guidance.cc_path import direction_feasibility
from mission.plan import Plan


def leader_findings(plan: Plan, flown: dict[int, Flown], duration_s: float) -> list[Finding]:
    """One finding per leader (see the module doc), from the plan's flight (``check.flight``)."""
    return [_finding(plan, vp, flown[vp.id], duration_s) for vp in plan.vehicles if vp.role == "leader"]


def _finding(plan: Plan, vp, flown: Flown, duration_s: float) -> Finding:
    sc = plan.scenario
    spec = sc.vehicle(vp.id)
    lo, hi = spec.turn_rate_limits
    tx, ty = sc.world.target_m
    feas = direction_feasibility(*spec.position_m, spec.gamma_rad, spec.speed_mps, tx, ty, vp.orbit_radius, lo, hi)
    arc, omega, cc_fits, _ = feas[vp.orbit_direction]
    name = "CCW" if vp.orbit_direction > 0 else "CW"
    data = {
        "orbit_radius": vp.orbit_radius,
        "direction": name.lower(),
        "arc_rate": arc,
        "orbit_rate": omega,
        "limits": [lo, hi],
        "radius_source": vp.radius_source,
        "cc_arc_fits": cc_fits,
        "joins": flown.converged,
        "t_joined": flown.t_converged,
    }
    desc = (
        f"orbit R = {vp.orbit_radius:.2f} m ({vp.radius_source}), {name} "
        f"({vp.direction_source}): CC arc {arc:+.3f} rad/s, orbit {omega:+.3f} rad/s, "
        f"limits [{lo:+.3f}, {hi:+.3f}]"
    )
    if not lo < omega < hi:
        return Finding(
            FAIL, "leader", desc + " — the orbit's own rate is outside the limits" + _hint(feas, vp), vp.id, data
        )
    if not flown.converged:
        why = (
            f" — flown alone under its own law it is not on its orbit by the end of the {duration_s:g} s run "
            f"(ends {flown.radius_final:.1f} m from the target)"
        )
        if not cc_fits:
            why += "; the CC arc does not fit its limits and the vector-field approach did not bring it in"
        return Finding(FAIL, "leader", desc + why + _hint(feas, vp), vp.id, data)
    joined = f"on its orbit from t = {flown.t_converged:.1f} s of {duration_s:g} s"
    if cc_fits:
        return Finding(OK, "leader", f"{desc}; flown, {joined}", vp.id, data)
    return Finding(
        INFO,
        "leader",
        f"{desc}: the CC arc does not fit the limits, so the leader flies its vector-field approach "
        f"instead; flown, {joined}",
        vp.id,
        data,
    )


def _hint(feas, vp) -> str:
    other = feas[-vp.orbit_direction]
    other_name = "CW" if vp.orbit_direction > 0 else "CCW"
    if vp.direction_source == "auto" and not other[2]:
        return "; no orbit direction has a CC arc inside the limits: change orbit_radius or the start"
    state = " (CC arc fits: set orbit_direction)" if other[2] else " (also outside)"
    return f"; the {other_name} orbit would need arc {other[0]:+.3f}, orbit {other[1]:+.3f}{state}"
