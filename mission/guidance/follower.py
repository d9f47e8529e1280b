"""The paper's bearing-only follower law (SPEC §3): u = sat(C1*e1 + C2*sin(e2)).

Inputs are only what a real follower has: its own heading, its out-neighbour's heading and
the line-of-sight bearing to it. No range, no target position.
"""

import numpy as np

from mission.guidance.angles import wrap


def follower_errors(gamma_i, gamma_j, los_ij):
    """Wrapped errors ``(e1, e2)``: e1 = gamma_j - gamma_i, e2 = lambda_ij - gamma_i (rad)."""
    return wrap(gamma_j - gamma_i), wrap(los_ij - gamma_i)


def follower_demand(gamma_i, gamma_j, los_ij, c1, c2):
    """Unsaturated turn-rate demand g(e1, e2) = C1*e1 + C2*sin(e2), rad/s (+ left)."""
    e1 = wrap(gamma_j - gamma_i)
    e2 = wrap(los_ij - gamma_i)
    return c1 * e1 + c2 * np.sin(e2)


def follower_turn_rate(gamma_i, gamma_j, los_ij, c1, c2, u_min, u_max):
    """Saturated follower command in ``[u_min, u_max]`` rad/s (+ left). Elementwise."""
    demand = follower_demand(gamma_i, gamma_j, los_ij, c1, c2)
    return np.minimum(np.maximum(demand, u_min), u_max)
