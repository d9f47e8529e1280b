"""Dubins kinematics at constant airspeed with a finite roll rate and steady wind. Pure numpy.

State arrays put the components on the last axis, so one aircraft ``(6,)`` and a batch
``(N, 6)`` go through the same code (one aircraft with plain-float arithmetic, see ``_OPS``):

    [east_m, north_m, up_m, psi_rad, phi_rad, airspeed_mps]

``psi`` is the MAVLink yaw (clockwise from north), ``phi`` the bank (+ right wing down), so a
coordinated turn has ``psi_dot = g*tan(phi)/V`` (docs/guides/guidance.md#frames-and-units: ``u = -psi_dot``). Position
is in a local ENU frame; the wind ``(east, north)`` moves the air mass, the aircraft flies in it.
"""

import math
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from vehicles.errors import VehicleConfigError
from vehicles.limits import (
    bank_from_turn_rate,
    saturate,
    saturate_scalar,
    turn_rate_from_bank,
    wrap,
    wrap_scalar,
)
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


def clip_bank(phi_rad, limits: AirframeLimits, _saturate=saturate):
    """Clip a bank command (rad, + right) to ``[-left, +right]``. Any shape (``_saturate``: the
    clip of the arithmetic in use, see ``_OPS``)."""
    return _saturate(phi_rad, -limits.bank_left_rad, limits.bank_right_rad)


def bank_for_yaw_rate(yaw_rate_radps, airspeed_mps):
    """Bank (rad, + right) of a coordinated turn at ``yaw_rate`` (rad/s, + clockwise): the
    MAVLink-sign face of :func:`vehicles.limits.bank_from_turn_rate` (turn rate = -yaw rate)."""
    return bank_from_turn_rate(-yaw_rate_radps, airspeed_mps)


def yaw_rate(phi_rad, airspeed_mps):
    """Coordinated-turn heading rate ``psi_dot`` (rad/s, + clockwise). Any shape: the MAVLink-sign
    face of :func:`vehicles.limits.turn_rate_from_bank`."""
    return -turn_rate_from_bank(phi_rad, airspeed_mps)


def _sinc_scalar(x: float) -> float:
    """``np.sinc`` for one float, by its formula (``sin(pi x) / (pi x)``, 1 at 0)."""
    y = math.pi * (x if x != 0.0 else 1.0e-20)
    return math.sin(y) / y


# The arithmetic step() is written in: numpy for a batch, plain floats for one aircraft. A mock
# vehicle steps one aircraft 50 times a second, and numpy on scalars was most of its cost
# (~1 us per call, a dozen calls a step). One formula either way; the tests hold the two equal.
_OPS = {
    "array": SimpleNamespace(
        float=lambda a: a, sin=np.sin, cos=np.cos, sqrt=np.sqrt, abs=np.abs, minimum=np.minimum, sign=np.sign,
        saturate=saturate, wrap=wrap, sinc=np.sinc, pack=lambda xs: np.stack(xs, axis=-1),
    ),
    "scalar": SimpleNamespace(
        float=float, sin=math.sin, cos=math.cos, sqrt=math.sqrt, abs=abs, minimum=min,
        sign=lambda x: float((x > 0.0) - (x < 0.0)), saturate=saturate_scalar, wrap=wrap_scalar,
        sinc=_sinc_scalar, pack=lambda xs: np.array(xs, dtype=float),
    ),
}  # fmt: skip


def step(state, bank_cmd_rad, airspeed_cmd_mps, up_cmd_m, dt_s, limits: AirframeLimits, wind_en_mps=(0.0, 0.0)):
    """Advance ``state`` (..., 6) by ``dt_s`` seconds; returns the new state.

    The bank moves toward the clipped command at most ``roll_rate`` per second; the heading
    integrates the coordinated turn at the mid-step bank, the position follows the exact arc of
    that turn (plus wind drift), airspeed and altitude slew toward their commands.
    """
    state = np.asarray(state, dtype=float)
    commands = (bank_cmd_rad, airspeed_cmd_mps, up_cmd_m)
    if state.shape == (STATE_SIZE,) and all(isinstance(c, float | int) for c in commands):  # np.float64 is a float
        return _step(_OPS["scalar"], state.tolist(), *map(float, commands), dt_s, limits, wind_en_mps)  # type: ignore[call-arg]  # mypy cannot count the three commands
    return _step(_OPS["array"], [state[..., k] for k in range(STATE_SIZE)], *commands, dt_s, limits, wind_en_mps)


def _step(xp, x, bank_cmd_rad, airspeed_cmd_mps, up_cmd_m, dt_s, limits, wind_en_mps):
    phi0 = x[PHI]
    v0 = x[V]
    target = clip_bank(bank_cmd_rad, limits, xp.saturate)
    max_dphi = limits.roll_rate_radps * dt_s
    phi1 = phi0 + xp.saturate(target - phi0, -max_dphi, max_dphi)

    max_dv = limits.accel_max_mps2 * dt_s
    v1 = v0 + xp.saturate(airspeed_cmd_mps - v0, -max_dv, max_dv)
    v_mid = 0.5 * (v0 + v1)

    climb = xp.saturate(limits.altitude_gain_per_s * (up_cmd_m - x[U]), -limits.climb_max_mps, limits.climb_max_mps)
    climb = xp.minimum(xp.abs(climb), 0.5 * v_mid) * xp.sign(climb)  # never steeper than 30°
    v_horizontal = xp.sqrt(v_mid**2 - climb**2)

    psi0 = x[PSI]
    rate = xp.float(yaw_rate(0.5 * (phi0 + phi1), v_mid))
    dpsi = rate * dt_s
    psi1 = psi0 + dpsi
    # Exact arc: integral of (sin psi, cos psi) over the step; sinc form stays finite at dpsi -> 0.
    half = 0.5 * dpsi
    chord = dt_s * v_horizontal * xp.sinc(half / np.pi)
    psi_chord = psi0 + half
    east = x[E] + chord * xp.sin(psi_chord) + wind_en_mps[0] * dt_s
    north = x[N] + chord * xp.cos(psi_chord) + wind_en_mps[1] * dt_s
    up = x[U] + climb * dt_s
    return xp.pack([east, north, up, xp.wrap(psi1), phi1, v1])


def ground_velocity_enu(state, wind_en_mps=(0.0, 0.0)):
    """Ground velocity (..., 2) east/north in m/s, ignoring the (small) climb component."""
    state = np.asarray(state, dtype=float)
    if state.shape == (STATE_SIZE,):
        xp, psi, v = _OPS["scalar"], float(state[PSI]), float(state[V])
    else:
        xp, psi, v = _OPS["array"], state[..., PSI], state[..., V]
    return xp.pack([v * xp.sin(psi) + wind_en_mps[0], v * xp.cos(psi) + wind_en_mps[1]])
