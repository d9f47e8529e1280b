"""The agent's own speed and height hold for PX4 OFFBOARD attitude flight, pure.

A fixed-wing attitude setpoint bypasses PX4's TECS (FixedwingPositionControl is not running in
OFFBOARD attitude control; the attitude and thrust are flown as sent), so the agent turns its
speed and height targets into the pitch and thrust of each setpoint: height error -> a climb
rate -> the flight-path angle; airspeed error -> thrust about FW_THR_TRIM, with an integral
for the thrust the airframe really needs (docs/reference/px4.md says why this and not
SET_POSITION_TARGET_*). No I/O, no clocks: the caller gives the vehicle's time stamps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

CLIMB_GAIN = 0.2  # 1/s: m/s of climb per m of height error (a 5 s time constant)
CLIMB_MAX_MPS = 5.0  # never ask more than this (PX4's FW_T_CLMB_MAX default)
THRUST_P = 0.05  # thrust per m/s of airspeed error
THRUST_I = 0.02  # thrust per m/s per s
INTEGRAL_LIMIT = 0.4  # of thrust


@dataclass(frozen=True)
class HoldLimits:
    """From the vehicle's parameters (FW_P_LIM_MIN/MAX degrees, FW_THR_MIN/TRIM/MAX)."""

    pitch_min_deg: float = -30.0
    pitch_max_deg: float = 30.0
    thr_min: float = 0.0
    thr_trim: float = 0.6
    thr_max: float = 1.0


@dataclass
class SpeedHeightHold:
    limits: HoldLimits = field(default_factory=HoldLimits)
    speed_mps: float | None = None  # targets; None: hold what it has when first asked
    height_m: float | None = None  # above home
    _integral: float = 0.0
    _last_t: float | None = None

    def step(self, t_s: float, height_m: float, airspeed_mps: float) -> tuple[float, float]:
        """``(pitch rad, thrust 0..1)`` for the sample at vehicle time ``t_s``."""
        lim = self.limits
        if self.height_m is None:
            self.height_m = height_m
        if self.speed_mps is None:
            self.speed_mps = airspeed_mps
        dt = 0.0 if self._last_t is None else min(max(t_s - self._last_t, 0.0), 0.5)
        self._last_t = t_s
        v = max(airspeed_mps, 1.0)
        climb = max(-CLIMB_MAX_MPS, min(CLIMB_MAX_MPS, CLIMB_GAIN * (self.height_m - height_m)))
        pitch = math.asin(max(-1.0, min(1.0, climb / v)))
        pitch = max(math.radians(lim.pitch_min_deg), min(math.radians(lim.pitch_max_deg), pitch))
        error = self.speed_mps - airspeed_mps
        self._integral = max(-INTEGRAL_LIMIT, min(INTEGRAL_LIMIT, self._integral + THRUST_I * error * dt))
        thrust = max(lim.thr_min, min(lim.thr_max, lim.thr_trim + THRUST_P * error + self._integral))
        return pitch, thrust


def quaternion(roll: float, pitch: float, yaw: float) -> list[float]:
    """``[w, x, y, z]`` of the body attitude (FRD in NED; ZYX Euler, as PX4's ``matrix::Eulerf``)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
