"""What one (gains, scene) pair scores: flown through the batch kernel, and certified (or not)
by `mission check`'s per-edge linearised stability. Runs on Dask workers; no I/O."""

import dataclasses
import functools
import math

import numpy as np

from mission.guidance.stability import edge_stability
from mission.plan import Plan
from mission.sim.run import simulate_many


@dataclasses.dataclass(frozen=True)
class PairResult:
    cell: int  # index into the flattened (C1, C2) grid
    scene: int
    converged: bool  # every vehicle in the 1% band over the last 10% of the run (docs/reference/summary.md#convergence)
    settling_s: float  # when the last vehicle entered the band for good (nan if not converged)
    certified: bool  # every follower edge has a stable equilibrium (as `mission check`)
    worst_max_real: float  # largest edge max Re(lambda), 1/s (inf: an edge has no equilibrium)


@functools.lru_cache(maxsize=65536)
def _edge_max_real(speed_i: float, speed_j: float, omega: float, c1: float, c2: float) -> float:
    # Scenes share speeds and (mostly) orbit rates, so the same edge recurs across scenes.
    return float(edge_stability(speed_i, speed_j, omega, c1, c2)["max_real"])


def worst_edge_max_real(plan: Plan, c1: float, c2: float) -> float:
    """Largest max Re(lambda) over the plan's follower edges at gains (c1, c2); -inf without edges."""
    return max(
        (_edge_max_real(e.speed_follower, e.speed_neighbour, e.omega, c1, c2) for e in plan.edges()),
        default=-math.inf,
    )


def evaluate_chunk(
    scenes: dict[int, Plan], jobs: list[tuple[int, int, float, float]], duration_s: float, dt_s: float
) -> list[PairResult]:
    """Fly every job ``(cell, scene, c1, c2)`` in one kernel call; score each."""
    plans = [
        dataclasses.replace(scenes[s], c1=float(c1), c2=float(c2), gains_source="sweep", vehicle_gains=())
        for _, s, c1, c2 in jobs
    ]
    summaries = simulate_many(plans, duration_s, dt_s)
    out = []
    for (cell, scene, c1, c2), plan, summary in zip(jobs, plans, summaries):
        converged = bool(summary["converged"])
        settling = max(v["t_converged"] for v in summary["vehicles"]) if converged else math.nan
        worst = worst_edge_max_real(plan, float(c1), float(c2))
        out.append(PairResult(cell, scene, converged, float(settling), worst < 0, worst))
    return out


def certificate_grid(plan: Plan, c1: np.ndarray, c2: np.ndarray) -> np.ndarray:
    """Worst edge max Re(lambda) of one plan over a (len(c2), len(c1)) grid of gains (1/s)."""
    return np.array([[worst_edge_max_real(plan, float(a), float(b)) for a in c1] for b in c2])
