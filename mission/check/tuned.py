"""`mission check --tune`'s lines: per follower, the designed gains, the certified decay, the
settle time the certificates expect and the one the batch kernel flew (mission.plan.design)."""

import math

from mission.check.finding import INFO, WARN, Finding
from mission.plan.design import PlanDesign


def tune_findings(design: PlanDesign, findings: list[Finding], took_s: float, airframe: str) -> list[Finding]:
    flown = {f.vehicle: f.data.get("t_converged") for f in findings if f.check == "flight"}
    out = []
    for vid, d in sorted(design.edges.items()):
        c = d.certificate
        settle = design.settle_s.get(vid, math.inf)
        t = flown.get(vid)
        msg = (
            f"designed C1 = {d.c1:g}, C2 = {d.c2:g} for edge {vid}->{c.neighbour} ({airframe} roll lag): "
            f"certified decay {c.decay:.4f} 1/s, expected settle {settle:.0f} s along its chain; "
            f"flown: {'not converged' if t is None else f'converged at {t:.1f} s'}"
        )
        data = {
            "c1": d.c1,
            "c2": d.c2,
            "neighbour": c.neighbour,
            "decay": c.decay,
            "expected_settle_s": settle if math.isfinite(settle) else None,
        }
        out.append(Finding(INFO, "tune", msg, vid, {**data, "t_converged": t}))
    for vid in design.undesigned:
        out.append(
            Finding(WARN, "tune", "no gains on the design grid certify this edge: it keeps the uniform pair", vid)
        )
    slowest = min((d.certificate.decay for d in design.edges.values()), default=math.nan)
    out.append(
        Finding(
            INFO,
            "tune",
            f"designed {len(design.edges)} edges in {took_s * 1e3:.0f} ms; slowest certified decay {slowest:.4f} 1/s",
            None,
            {"slowest_decay": slowest if math.isfinite(slowest) else None, "design_s": took_s},
        )
    )
    return out
