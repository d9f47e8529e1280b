"""Pure geometry the monitor needs when no scenario is given: where a turning aircraft's circle is.

A leader holding its orbit turns about the target, so the centre of its circle of curvature *is*
the target and ``v/|u|`` its orbit radius; that is all the state messages carry about the target.
Arrays put components on the last axis, so one aircraft (``(2,)``) and many (``(N, 2)``) go
through the same code. ENU metres, radians, rad/s (+ = left, CCW).
"""

from __future__ import annotations

import numpy as np

# Below this turn rate an aircraft is flying (nearly) straight and its circle is meaningless:
# 0.005 rad/s is a 6 km radius at 30 m/s, far wider than any orbit the stack flies.
MIN_TURN_RATE_RADPS = 0.005


def curvature_circle(xy_m, gamma_rad, speed_mps, turn_rate_radps) -> tuple[np.ndarray, np.ndarray]:
    """Centre ``(..., 2)`` (ENU m) and radius ``(...)`` (m) of each aircraft's circle of curvature.

    The centre lies on the left normal of the heading at signed distance ``v/u`` (left of the
    aircraft for a left turn). NaN where ``|u| < MIN_TURN_RATE_RADPS``.
    """
    xy = np.asarray(xy_m, dtype=float)
    gamma = np.asarray(gamma_rad, dtype=float)
    v = np.asarray(speed_mps, dtype=float)
    u = np.asarray(turn_rate_radps, dtype=float)
    turning = np.abs(u) >= MIN_TURN_RATE_RADPS
    signed_r = np.where(turning, v / np.where(turning, u, 1.0), np.nan)
    left_normal = np.stack([-np.sin(gamma), np.cos(gamma)], axis=-1)
    centre = xy + signed_r[..., None] * left_normal
    return centre, np.abs(signed_r)


def estimate_target(centres_m) -> tuple[float, float] | None:
    """The target as the mean of the leaders' curvature centres ``(N, 2)``; None if none is finite."""
    c = np.asarray(centres_m, dtype=float).reshape(-1, 2)
    c = c[np.all(np.isfinite(c), axis=-1)]
    if len(c) == 0:
        return None
    mean = c.mean(axis=0)
    return float(mean[0]), float(mean[1])
