"""Each follower edge certified with the aircraft in it (mission.plan.certificate): the roll lag
of the airframe that flies it, the damping, the saturation margin, and in air-frame wind the lap
forcing at the design wind. One line per edge, under the follower's own gains.

Not certified is a WARN, not a failure: the batch kernel `mission check` flies has no roll lag,
and its flight line says whether the plan converges there; this line says what a real aircraft
adds (docs/guides/guidance.md#per-follower-gains).
"""

import math

from mission.check.finding import OK, WARN, Finding
from mission.plan import Plan
from mission.plan.certificate import DISTURBANCE_RAD, plan_certificates


def _finite(x: float) -> float | None:
    """JSON has no inf or nan: a missing equilibrium or mode is null."""
    return float(x) if math.isfinite(x) else None


def aircraft_findings(plan: Plan, airframe: str) -> list[Finding]:
    out = []
    for c in plan_certificates(plan, airframe):
        data = {
            "neighbour": c.neighbour,
            "c1": c.c1,
            "c2": c.c2,
            "airframe": airframe,
            "roll_lag_s": round(c.tau_s, 3),
            "decay": _finite(c.decay),
            "damping": _finite(c.damping),
            "frequency": _finite(c.frequency),
            "headroom": c.headroom,
            "margin": _finite(c.margin),
            "forcing_gain": _finite(c.forcing_gain),
            "settle_s": None if math.isinf(c.settle_s) else round(c.settle_s, 1),
            "certified": c.certified,
        }
        forcing = f", lap forcing {c.forcing_demand:.3f} rad/s (gain {c.forcing_gain:.2f})" if c.forcing_demand else ""
        msg = (
            f"edge {c.follower}->{c.neighbour} with C1 = {c.c1:g}, C2 = {c.c2:g} and a {c.tau_s:.2f} s roll lag "
            f"({airframe}): decay {c.decay:.4f} 1/s (1% in {c.settle_s:.0f} s), damping {c.damping:.2f}, "
            f"saturation margin {c.margin:+.3f} of {c.headroom:.3f} rad/s after {DISTURBANCE_RAD:g} rad of error{forcing}"
        )
        if c.certified:
            out.append(Finding(OK, "aircraft", msg, c.follower, data))
        else:
            out.append(
                Finding(WARN, "aircraft", msg + " — not certified: " + "; ".join(c.failures()), c.follower, data)
            )
    return out
