"""Loiter guidance: a vector field onto a circle about a fixed centre. Pure numpy.

Used by the vehicle endpoint in LOITER/RTL/AUTO and after the GUIDED setpoint timeout.
Frame ENU metres; course ``chi`` and the returned turn rate follow docs/guides/guidance.md#frames-and-units (CCW from
east, + = left turn). ``direction`` is +1 for a counter-clockwise orbit, -1 for clockwise.
"""

import numpy as np

from vehicles.limits import G_MPS2

CONVERGENCE_GAIN = 2.0  # how sharply the field bends onto the circle (dimensionless)
COURSE_GAIN_PER_S = 0.8  # turn rate per rad of course error


def loiter_turn_rate(rel_en_m, course_rad, groundspeed_mps, radius_m, direction):
    """Turn rate (rad/s, + left) that flies the circle of ``radius_m`` about the origin of
    ``rel_en_m`` (..., 2), the aircraft's position relative to the centre."""
    rel = np.asarray(rel_en_m, dtype=float)
    distance = np.hypot(rel[..., 0], rel[..., 1])
    theta = np.arctan2(rel[..., 1], rel[..., 0])
    desired = theta + direction * (np.pi / 2 + np.arctan(CONVERGENCE_GAIN * (distance - radius_m) / radius_m))
    error = np.pi - np.mod(np.pi - (desired - course_rad), 2.0 * np.pi)
    feedforward = direction * groundspeed_mps / np.maximum(distance, radius_m)
    return feedforward + COURSE_GAIN_PER_S * error


def loiter_plan(radius_m, speed_mps, bank_left_rad, bank_right_rad):
    """Direction and radius a damaged aircraft can hold: orbit toward its stronger side, at
    least 1.25x the tightest radius that side allows. Returns ``(direction, radius_m)``."""
    direction = 1 if bank_left_rad >= bank_right_rad else -1  # left bank = CCW orbit
    bank = max(bank_left_rad, bank_right_rad)
    tightest = speed_mps**2 / (G_MPS2 * np.tan(bank))
    return direction, float(max(radius_m, 1.25 * tightest))


def holdable_radius(radius_m, speed_mps, bank_rad):
    """The loiter radius an aircraft banking at most ``bank_rad`` toward the orbit's side can
    hold: at least 1.25x its tightest turn (a damaged side flies a wider circle, as ArduPlane's
    L1 loiter does when the roll limit saturates)."""
    tightest = speed_mps**2 / (G_MPS2 * np.tan(max(bank_rad, 1e-3)))
    return float(max(radius_m, 1.25 * tightest))
