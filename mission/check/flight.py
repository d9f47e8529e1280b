"""The plan flown through the batch kernel, for the questions the theory cannot answer.

The theory certifies *local* things: each follower edge's equilibrium is stable (a
linearisation), Theorem 3's rate fits the limits, a leader's CC arc fits. Whether an aircraft
actually reaches its orbit from where it starts, within the run, is a global question about a
saturated nonlinear system, and random scenes show the certificates do not settle it:

- a leader whose CC arc does not fit flies its vector-field approach and joins anyway;
- an edge that is stable but decays at 0.001 1/s needs thousands of seconds to settle;
- a follower whose orbit rate sits close to one of its limits (say 90% of u_max) can lock into
  a saturated cycle hundreds of metres wide although its equilibrium is locally stable (the
  linearisation holds only while the command is not clipped; the paper's GAS claim does not
  hold, see docs/guides/guidance.md).

So `mission check` also flies the plan, with the same kernel, duration and step as `mission sim`,
and judges every aircraft by the same rule: within 1% of its expected radius and rate over the
last 10% of the run. The certificates stay in the answer: they say *why* a flight fails.
"""

from collections.abc import Callable
from dataclasses import dataclass

from mission.check.finding import FAIL, OK, Finding
from mission.plan import Plan, VehiclePlan


@dataclass(frozen=True)
class Flown:
    converged: bool  # in the 1% band over the last 10% of the run
    t_converged: float | None  # s, when it entered the band for good
    radius_final: float | None  # m from the target at the end of the run
    saturated_s: float  # s with the command clipped


# A flight line's verdict on one aircraft: (passed, message, data), or None for no line.
Verdict = tuple[bool, str, dict] | None


def fly_many(plans: list[Plan], duration_s: float, dt_s: float) -> list[dict[int, Flown]]:
    """Every aircraft of each of ``plans`` flown by the batch kernel, all in one call: one
    {id: Flown} per plan, in order."""
    from mission.sim.run import simulate_many  # numba loads only when a check runs

    return [flown_from(s) for s in simulate_many(plans, duration_s, dt_s)]


def fly(plan: Plan, duration_s: float, dt_s: float) -> dict[int, Flown]:
    """Every aircraft of ``plan`` flown by the batch kernel: {id: Flown}."""
    (flown,) = fly_many([plan], duration_s, dt_s)
    return flown


def flight_lines(plan: Plan, check: str, judge: Callable[[VehiclePlan], Verdict]) -> list[Finding]:
    """The ``check`` line of every aircraft ``judge`` has a verdict on, OK or FAIL, in plan order
    (the flight line here, the wind-flight line in mission.check.wind_flight)."""
    out = []
    for vp in plan.vehicles:
        verdict = judge(vp)
        if verdict is not None:
            passed, msg, data = verdict
            out.append(Finding(OK if passed else FAIL, check, msg, vp.id, data))
    return out


def flown_from(summary: dict) -> dict[int, Flown]:
    """{id: Flown} from a batch-kernel summary."""
    return {
        v["id"]: Flown(v["converged"], v["t_converged"], v["radius_final"], v["saturated_s"] or 0.0)
        for v in summary["vehicles"]
    }


def follower_findings(
    plan: Plan, flown: dict[int, Flown], duration_s: float, theory_failed: frozenset[int] = frozenset()
) -> list[Finding]:
    """One line per follower that has a leader to follow: did it reach its orbit in the run?
    ``theory_failed``: followers a theory line already fails (the flight line then points there)."""

    def judge(vp: VehiclePlan) -> Verdict:
        if vp.role != "follower" or vp.omega_root is None:
            return None
        f = flown[vp.id]
        data = {"converged": f.converged, "t_converged": f.t_converged, "radius_final": f.radius_final}
        if f.converged:
            orbit = f"within 1% of its orbit ({vp.radius_expected:.1f} m)"
            return True, f"flown, {orbit} from t = {f.t_converged:.1f} s of {duration_s:g} s", data
        return False, _not_converged(vp, f, duration_s) + _why(plan, vp, vp.id in theory_failed), data

    return flight_lines(plan, "flight", judge)


def _not_converged(vp: VehiclePlan, f: Flown, duration_s: float) -> str:
    """The flight line of a follower not in the band at the end of the run (its hint follows)."""
    end = "-" if f.radius_final is None else f"{f.radius_final:.1f}"
    return (
        f"flown from its start, it is not within 1% of its orbit over the last 10% of the {duration_s:g} s run "
        f"(ends {end} m from the target, expected {vp.radius_expected:.1f} m; command clipped "
        f"{f.saturated_s:.0f} s)"
    )


def _why(plan: Plan, vp, theory_says: bool) -> str:
    """The likeliest reason, from the plan's own numbers (a hint, not a proof)."""
    if theory_says:
        return ": as its failed stability or saturation line above predicts"
    lo, hi = plan.scenario.vehicle(vp.id).turn_rate_limits
    w = vp.omega_root
    used = w / hi if w > 0 else w / lo
    hints = []
    if used > 0.8:
        hints.append(
            f"its orbit rate {w:+.3f} rad/s uses {100 * used:.0f}% of its {'left' if w > 0 else 'right'} limit, "
            "leaving little room to correct (it can lock into a saturated cycle)"
        )
    if vp.root_leader is not None:
        hints.append(
            "a longer run, other gains or a start nearer the orbit may converge (`mission sim --plot` shows it)"
        )
    return ": " + "; ".join(hints) if hints else ""
