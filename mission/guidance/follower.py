"""The paper's bearing-only follower law (docs/guides/guidance.md): u = sat(C1*e1 + C2*sin(e2)).

Inputs are only what a real follower has: its own heading, its out-neighbour's heading and
the line-of-sight bearing to it. No range, no target position.
"""

import numpy as np

from mission.guidance.angles import saturate, wrap


def follower_errors(gamma_i, gamma_j, los_ij):
    """Wrapped errors ``(e1, e2)``: e1 = gamma_j - gamma_i, e2 = lambda_ij - gamma_i (rad)."""
    return wrap(gamma_j - gamma_i), wrap(los_ij - gamma_i)


def follower_demand_unit(gamma_i, gamma_j, los_cos, los_sin, cos_gamma_i, sin_gamma_i, c1, c2):
    """The law's core with the bearing as a unit vector ``(cos lambda, sin lambda)``.

    ``sin(e2) = sin(lambda - gamma_i)`` is expanded exactly, so a caller that already has
    the line-of-sight vector and its own heading's cos/sin (the batch kernel, which needs them
    for the kinematics anyway) pays no atan2 and no extra sin. A zero vector (i on top of j,
    bearing undefined) makes the bearing term zero.
    """
    return c1 * wrap(gamma_j - gamma_i) + c2 * (los_sin * cos_gamma_i - los_cos * sin_gamma_i)


def follower_demand(gamma_i, gamma_j, los_ij, c1, c2):
    """Unsaturated turn-rate demand g(e1, e2) = C1*e1 + C2*sin(e2), rad/s (+ left)."""
    return follower_demand_unit(
        gamma_i, gamma_j, np.cos(los_ij), np.sin(los_ij), np.cos(gamma_i), np.sin(gamma_i), c1, c2
    )


def los_unit(x_i, y_i, x_j, y_j):
    """Unit line-of-sight vector from i to j; (0, 0) when they coincide.

    ``sqrt`` of the squared range, not ``hypot``: ranges here are metres, far from overflow,
    and this is the batch kernel's innermost loop. Below 1e-150 m the vector fades to zero
    (i on top of j: no bearing) instead of dividing by an underflowed range.
    """
    dx = x_j - x_i
    dy = y_j - y_i
    r = np.sqrt(np.maximum(dx * dx + dy * dy, 1e-300))
    return dx / r, dy / r


def follower_turn_rate(gamma_i, gamma_j, los_ij, c1, c2, u_min, u_max):
    """Saturated follower command in ``[u_min, u_max]`` rad/s (+ left). Elementwise."""
    return saturate(follower_demand(gamma_i, gamma_j, los_ij, c1, c2), u_min, u_max)
