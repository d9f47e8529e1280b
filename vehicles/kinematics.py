"""Dubins kinematics at constant airspeed with a finite roll rate and steady wind. Pure numpy.

State arrays put the components on the last axis, so one aircraft ``(6,)`` and a batch
``(N, 6)`` go through the same code:

    [east_m, north_m, up_m, psi_rad, phi_rad, airspeed_mps]

``psi`` is the MAVLink yaw (clockwise from north), ``phi`` the bank (+ right wing down), so a
coordinated turn has ``psi_dot = g*tan(phi)/V`` (SPEC §2: ``u = -psi_dot``). Position is in a
local ENU frame; the wind ``(east, north)`` moves the air mass, the aircraft flies in it.
"""

from dataclasses import dataclass

import numpy as np

from vehicles.errors import VehicleConfigError
from vehicles.limits import bank_from_turn_rate, saturate, turn_rate_from_bank, wrap
from vehicles.registry import MOCK_ROLL_RATE_DPS

E, N, U, PSI, PHI, V = range(6)
STATE_SIZE = 6


@dataclass(frozen=True)
class AirframeLimits:
    """Physical limits of one airframe. Angles in rad, both bank limits positive."""

    bank_left_rad: float
    bank_right_rad: float
    roll_rate_radps: float = np.radians(MOCK_ROLL_RATE_DPS)
    climb_max_mps: float = 5.0
    accel_max_mps2: float = 1.0
    altitude_gain_per_s: float = 0.5  # climb = gain * altitude error, clipped

    def __post_init__(self):
        for name in ("bank_left_rad", "bank_right_rad"):
            value = getattr(self, name)
            if not (0.0 < value < np.pi / 2):
                raise VehicleConfigError(f"{name} must be in (0, pi/2) rad, got {value!r}")
        if not self.roll_rate_radps > 0.0:
            raise VehicleConfigError(f"roll_rate_radps must be > 0, got {self.roll_rate_radps!r}")


def clip_bank(phi_rad, limits: AirframeLimits):
    """Clip a bank command (rad, + right) to ``[-left, +right]``. Any shape."""
    return saturate(phi_rad, -limits.bank_left_rad, limits.bank_right_rad)


def bank_for_yaw_rate(yaw_rate_radps, airspeed_mps):
    """Bank (rad, + right) of a coordinated turn at ``yaw_rate`` (rad/s, + clockwise): the
    MAVLink-sign face of :func:`vehicles.limits.bank_from_turn_rate` (turn rate = -yaw rate)."""
    return bank_from_turn_rate(-yaw_rate_radps, airspeed_mps)


def yaw_rate(phi_rad, airspeed_mps):
    """Coordinated-turn heading rate ``psi_dot`` (rad/s, + clockwise). Any shape: the MAVLink-sign
    face of :func:`vehicles.limits.turn_rate_from_bank`."""
    return -turn_rate_from_bank(phi_rad, airspeed_mps)


def step(state, bank_cmd_rad, airspeed_cmd_mps, up_cmd_m, dt_s, limits: AirframeLimits, wind_en_mps=(0.0, 0.0)):
    """Advance ``state`` (..., 6) by ``dt_s`` seconds; returns the new state.

    The bank moves toward the clipped command at most ``roll_rate`` per second; the heading
    integrates the coordinated turn at the mid-step bank, the position follows the exact arc of
    that turn (plus wind drift), airspeed and altitude slew toward their commands.
    """
    state = np.asarray(state, dtype=float)
    phi0 = state[..., PHI]
    v0 = state[..., V]
    target = clip_bank(bank_cmd_rad, limits)
    max_dphi = limits.roll_rate_radps * dt_s
    phi1 = phi0 + saturate(target - phi0, -max_dphi, max_dphi)

    max_dv = limits.accel_max_mps2 * dt_s
    v1 = v0 + saturate(airspeed_cmd_mps - v0, -max_dv, max_dv)
    v_mid = 0.5 * (v0 + v1)

    climb = saturate(
        limits.altitude_gain_per_s * (up_cmd_m - state[..., U]), -limits.climb_max_mps, limits.climb_max_mps
    )
    climb = np.minimum(np.abs(climb), 0.5 * v_mid) * np.sign(climb)  # never steeper than 30°
    v_horizontal = np.sqrt(v_mid**2 - climb**2)

    psi0 = state[..., PSI]
    rate = yaw_rate(0.5 * (phi0 + phi1), v_mid)
    dpsi = rate * dt_s
    psi1 = psi0 + dpsi
    # Exact arc: integral of (sin psi, cos psi) over the step; sinc form stays finite at dpsi -> 0.
    half = 0.5 * dpsi
    chord = dt_s * v_horizontal * np.sinc(half / np.pi)
    psi_chord = psi0 + half
    east = state[..., E] + chord * np.sin(psi_chord) + wind_en_mps[0] * dt_s
    north = state[..., N] + chord * np.cos(psi_chord) + wind_en_mps[1] * dt_s
    up = state[..., U] + climb * dt_s
    return np.stack([east, north, up, wrap(psi1), phi1, v1], axis=-1)


def ground_velocity_enu(state, wind_en_mps=(0.0, 0.0)):
    """Ground velocity (..., 2) east/north in m/s, ignoring the (small) climb component."""
    state = np.asarray(state, dtype=float)
    psi = state[..., PSI]
    v = state[..., V]
    return np.stack([v * np.sin(psi) + wind_en_mps[0], v * np.cos(psi) + wind_en_mps[1]], axis=-1)
