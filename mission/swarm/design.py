"""`mission swarm`'s planning step: when the scenario gives no gains, design them per follower.

A scenario with neither a ``[guidance]`` pair nor any vehicle's ``gains`` leaves the choice to
the stack. One uniform pair must suit the slowest edge, so the swarm designs each follower's pair
as `mission check --tune --refine` does (docs/guides/guidance.md#per-follower-gains): the largest
certified decay per edge (roll lag, damping, saturation and lap-forcing margins), then the
certified candidates flown through the batch kernel, one graph level at a time, keeping the one
that settles soonest. ``--uniform-gains`` keeps the certified uniform pair instead.

Every agent builds its own plan from the scenario file it is given, so the designed gains are
written into a copy of the scenario in the log directory (loaded again, and its plan compared
with the design, before anything starts), and that copy is what the swarm's processes read.
"""

import math
import time
from dataclasses import dataclass
from pathlib import Path

from mission.check.refine import REFINE_DT_S
from mission.errors import MissionError
from mission.plan import Plan, build_plan
from mission.plan.design import PlanDesign, design_plan
from mission.plan.roll_lag import BACKENDS
from mission.plan.write_back import with_gains
from mission.scenario.loader import scenario_from_toml


@dataclass(frozen=True)
class SwarmDesign:
    design: PlanDesign
    flown_s: dict[int, float | None]  # follower id -> t_converged in the batch kernel (None: not converged)
    took_s: float


def wants_design(plan: Plan) -> bool:
    """True when the scenario leaves every gain to the stack (no [guidance] pair, no vehicle's own)."""
    return plan.gains_source == "certified" and not plan.vehicle_gains


def design_for_swarm(plan: Plan, backend: str, duration_s: float, dt_s: float) -> SwarmDesign:
    """Each follower's gains for ``plan``, designed and refined by flight for ``backend``'s roll lag."""
    from mission.check.refine import refine_by_flight
    from mission.sim.run import simulate_many  # numba loads only when the swarm designs

    t0 = time.perf_counter()
    airframe = backend if backend in BACKENDS else "mock"
    dt = max(dt_s, REFINE_DT_S)
    design = refine_by_flight(design_plan(plan, airframe), airframe, duration_s, dt)
    (summary,) = simulate_many([design.plan], duration_s, dt)
    flown = {v["id"]: (v["t_converged"] if v["converged"] else None) for v in summary["vehicles"]}
    return SwarmDesign(design, flown, time.perf_counter() - t0)


def write_designed_scenario(scenario_path: Path, design: PlanDesign, log_dir: Path) -> tuple[Path, Plan]:
    """The scenario with the designed gains, as ``log_dir/<name>-designed.toml``, and its plan.

    Refuses (MissionError) if the written file does not load or does not plan to the same gains
    and graph: every agent reads this file, so it must give what was designed."""
    plan = design.plan
    gains = {vid: (a, b) for vid, a, b, src in plan.vehicle_gains if src == "designed"}
    text = with_gains(scenario_path.read_text(encoding="utf-8"), gains)
    out = log_dir / f"{plan.scenario.name}-designed.toml"
    again = build_plan(scenario_from_toml(text, source=str(out)))
    same_graph = all(a.out_neighbour == b.out_neighbour for a, b in zip(again.vehicles, plan.vehicles))
    same_gains = all(
        all(math.isclose(x, y, rel_tol=1e-6) for x, y in zip(again.gains_of(v), plan.gains_of(v))) for v in gains
    )
    if not (same_graph and same_gains):
        raise MissionError(f"{out}: the scenario written with the designed gains does not plan to them (a bug)")
    out.write_text(text, encoding="utf-8")
    return out, again


def design_lines(sd: SwarmDesign, airframe: str) -> list[str]:
    """What the swarm prints about the design: a head line and one line per follower."""
    d = sd.design
    lines = [
        f"mission swarm: no gains in the scenario: designed per follower ({airframe} roll lag, refined by flight) "
        f"in {sd.took_s:.2f} s; --uniform-gains flies the certified uniform pair "
        f"C1 = {d.plan.c1:g}, C2 = {d.plan.c2:g} instead"
    ]
    for vid, e in sorted(d.edges.items()):
        settle = d.settle_s.get(vid, math.inf)
        t = sd.flown_s.get(vid)
        lines.append(
            f"mission swarm:   follower {vid} -> {e.certificate.neighbour}: C1 = {e.c1:g}, C2 = {e.c2:g}, "
            f"certified decay {e.certificate.decay:.4f} 1/s, expected settle "
            f"{'-' if not math.isfinite(settle) else f'{settle:.0f} s'} (certificate), "
            f"{'not converged' if t is None else f'{t:.0f} s'} (batch kernel)"
        )
    for vid in d.undesigned:
        lines.append(f"mission swarm:   follower {vid}: no certified pair on the design grid, keeps the uniform pair")
    return lines
