"""Choose follower gains (C1, C2) that make every edge of a scenario locally stable.

Gains are global to a scenario, so we search a log grid and score each pair by the slowest
edge's decay rate (-max Re lambda), capped at a useful target so that ever-larger gains (which
saturate more and fight roll lag on real aircraft) win nothing; ties go to the gentler pair.
"""

from dataclasses import dataclass

import numpy as np

from mission.guidance.stability import edge_stability


@dataclass(frozen=True)
class Edge:
    follower: int
    neighbour: int
    speed_follower: float
    speed_neighbour: float
    omega: float  # steady rate of the root leader (rad/s)


def worst_decay(edges, c1, c2):
    """Slowest decay rate over edges (1/s, > 0 means all stable); -inf if an edge has no equilibrium."""
    worst = np.inf
    for e in edges:
        m = edge_stability(e.speed_follower, e.speed_neighbour, e.omega, c1, c2)["max_real"]
        worst = min(worst, -m)
    return worst


def suggest_gains(edges, n_grid=14):
    """Best (c1, c2, decay) on a grid relative to the slowest orbit rate, or None if no edges."""
    if not edges:
        return None
    w = min(abs(e.omega) for e in edges)
    target = 0.3 * w  # decay faster than this buys little and costs saturation
    best = None
    for c1 in w * np.geomspace(0.35, 3.0, n_grid):
        for c2 in w * np.geomspace(0.05, 1.5, n_grid):
            decay = worst_decay(edges, c1, c2)
            score = min(decay, target) - 1e-3 * (c1 + c2) / w
            if best is None or score > best[0]:
                best = (score, float(c1), float(c2), float(decay))
    _, c1, c2, decay = best
    return round(c1, 3), round(c2, 3), decay
