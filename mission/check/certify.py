"""`mission check`'s whole answer for one plan: every finding, in the order they are printed."""

from mission.check.aircraft import aircraft_findings
from mission.check.airframe import airframe_checks
from mission.check.fence import safety_checks
from mission.check.finding import Finding
from mission.check.flight import fly, follower_findings
from mission.check.leader import leader_findings
from mission.check.theory import theory_findings
from mission.check.wind import wind_checks
from mission.check.wind_flight import batch_converged, fly_wind_directions, wind_flight_findings
from mission.plan import Plan


def certify(
    plan: Plan, duration_s: float | None = None, dt_s: float | None = None, airframe: str = "mock"
) -> list[Finding]:
    """All findings: the graph, each leader under the law it flies, Theorem 3, edge stability and
    gains, each edge with ``airframe``'s roll lag, each follower's flight, safety and airframes,
    and in wind each aircraft against the design wind, flown from every direction too.
    The flight lasts ``duration_s`` at step ``dt_s`` (default: the scenario's ``[sim]``, the run
    `mission sim` judges)."""
    duration = plan.scenario.sim.duration_s if duration_s is None else duration_s
    dt = plan.scenario.sim.dt_s if dt_s is None else dt_s
    flown = fly(plan, duration, dt)
    windy = fly_wind_directions(plan, duration, dt)  # {} without a design wind
    theory = theory_findings(plan)
    graph = [f for f in theory if f.check in ("graph", "assumption1")]
    rest = [f for f in theory if f.check not in ("graph", "assumption1")]
    return (
        graph
        + leader_findings(plan, flown, duration)
        + rest
        + aircraft_findings(plan, airframe)
        + follower_findings(
            plan, flown, duration, frozenset(f.vehicle for f in rest if f.status == "fail" and f.vehicle is not None)
        )
        + safety_checks(plan)
        + airframe_checks(plan.scenario)
        + wind_checks(plan, batch_converged(windy))
        + wind_flight_findings(plan, windy, duration)
    )


def failed(findings: list[Finding]) -> bool:
    return any(f.status == "fail" for f in findings)
