"""Turn-rate <-> bank conversions and asymmetric limits (docs/guides/guidance.md#frames-and-units). Pure numpy, no I/O.

Frames: turn rate ``u = d(gamma)/dt`` in rad/s, positive = left (counter-clockwise).
Bank ``phi`` in rad, MAVLink sign: positive = right wing down = clockwise turn.
A coordinated turn at airspeed ``V`` has ``u = -g*tan(phi)/V``.
"""

import math

import numpy as np

G_MPS2 = 9.80665
TWO_PI = 2.0 * np.pi


def wrap(angle_rad):
    """Wrap an angle (rad) to [-pi, pi). Elementwise, any shape; numba-compilable.

    The one angle wrap of the stack: guidance, kinematics, the JSBSim bridge (through
    :func:`wrap_scalar`) and both batch engines use it (docs/guides/guidance.md#frames-and-units frames)."""
    return angle_rad - TWO_PI * np.floor((angle_rad + np.pi) / TWO_PI)


def wrap_scalar(angle_rad: float) -> float:
    """:func:`wrap` for one plain float (the same formula, so the same value): the JSBSim bridge
    wraps one heading per telemetry read, where a numpy scalar costs more than the arithmetic."""
    return angle_rad - TWO_PI * math.floor((angle_rad + math.pi) / TWO_PI)


def turn_rate_from_bank(phi_rad, speed_mps):
    """Coordinated turn rate (rad/s, + left) for bank ``phi_rad`` (+ right) at ``speed_mps``. Any shape."""
    return -G_MPS2 * np.tan(phi_rad) / speed_mps


def bank_from_turn_rate(u_radps, speed_mps):
    """Bank (rad, + right) that gives turn rate ``u_radps`` (+ left) at ``speed_mps``. Any shape."""
    return -np.arctan(u_radps * speed_mps / G_MPS2)


def turn_rate_limits_from_bank(bank_left_deg, bank_right_deg, speed_mps):
    """Turn-rate limits ``(u_min, u_max)`` in rad/s from bank limits in degrees (both positive).

    ``u_max = g*tan(left)/V`` (left turn, positive), ``u_min = -g*tan(right)/V``.
    """
    u_max = G_MPS2 * np.tan(np.radians(bank_left_deg)) / speed_mps
    u_min = -G_MPS2 * np.tan(np.radians(bank_right_deg)) / speed_mps
    return u_min, u_max


def bank_limits_from_turn_rate(u_min_radps, u_max_radps, speed_mps):
    """Inverse of :func:`turn_rate_limits_from_bank`: ``(bank_left_deg, bank_right_deg)``, both positive."""
    left = np.degrees(np.arctan(u_max_radps * speed_mps / G_MPS2))
    right = np.degrees(np.arctan(-u_min_radps * speed_mps / G_MPS2))
    return left, right


def saturate(u, u_min, u_max):
    """Asymmetric clip of a turn-rate command to ``[u_min, u_max]``. Broadcasts."""
    return np.minimum(np.maximum(u, u_min), u_max)


def saturate_scalar(x: float, lo: float, hi: float) -> float:
    """:func:`saturate` for one plain float: the JSBSim inner loops clip a few scalars per control
    tick, where a numpy call costs more than the arithmetic (same result, no array)."""
    return lo if x < lo else hi if x > hi else x
