"""The agent's own speed and height hold for PX4 OFFBOARD attitude flight, pure.

A fixed-wing attitude setpoint bypasses PX4's TECS (FixedwingPositionControl is not running in
OFFBOARD attitude control; the attitude and thrust are flown as sent), so the agent turns its
speed and height targets into the pitch and thrust of each setpoint (docs/reference/px4.md says
why this and not SET_POSITION_TARGET_*). A TECS-lite, two decoupled PI loops:

- height error -> a climb rate (P plus an integral, so a steady sink, e.g. from thrust below
  trim, is flown out) -> the flight-path angle. The integral acts on the height's lag behind a
  reference model of the P loop itself (the target approached at CLIMB_GAIN, at most
  CLIMB_MAX_MPS): a change of target that the aircraft follows adds nothing to it, so it does
  not overshoot, and only what the P loop cannot hold (a sink, a thrust deficit) builds it up;
- airspeed error -> an airspeed to fly (P plus an integral for what the airframe really needs),
  on a *low-passed* airspeed: a gust moves the airspeed for the gust's seconds, and chasing it
  with thrust cuts thrust below trim on every gust that reads fast, which sinks -> thrust,
  through a schedule about trim built from the vehicle's parameters: FW_THR_TRIM flies
  FW_AIRSPD_TRIM, FW_THR_MAX FW_AIRSPD_MAX and FW_THR_MIN FW_AIRSPD_MIN, linear between, each
  side scaled by its own span (the steady map docs/reference/px4.md's attitude-flight model
  assumes; one m/s costs ~20x more thrust below trim than above for a c172x whose minimum is
  2 m/s under trim and maximum 25 m/s over). Without the airspeeds, THRUST_P per m/s.

Anti-windup: each integral is frozen while its output sits on a limit (climb at CLIMB_MAX_MPS or
the pitch at FW_P_LIM_*, thrust at FW_THR_MIN/MAX) and the error would push it further, and
clamped. No I/O, no clocks: the caller gives the vehicle's time stamps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

CLIMB_GAIN = 0.2  # 1/s: m/s of climb per m of height error (a 5 s time constant)
CLIMB_I = 0.02  # 1/s^2: m/s of climb per m.s of height error (slow beside the P: a 50 s reset)
CLIMB_I_LIMIT = 2.0  # m/s: the integral's share of the climb, either way
CLIMB_MAX_MPS = 5.0  # never ask more than this (PX4's FW_T_CLMB_MAX default)
AIRSPEED_TAU_S = 3.0  # the airspeed low-pass the thrust acts on (gusts: seconds, speed changes: tens)
SPEED_P = 0.25  # m/s flown per m/s of (filtered) airspeed error (the target itself is fed forward)
SPEED_I = 0.05  # m/s flown per m/s per s (a 20 s reset)
SPEED_I_LIMIT = 10.0  # m/s
THRUST_P = 0.05  # thrust per m/s flown off trim, when the vehicle gives no FW_AIRSPD_*
MAX_DT_S = 0.5  # a longer gap (a pause, a lost stream) integrates as this much


@dataclass(frozen=True)
class HoldLimits:
    """From the vehicle's parameters (FW_P_LIM_MIN/MAX degrees, FW_THR_MIN/TRIM/MAX)."""

    pitch_min_deg: float = -30.0
    pitch_max_deg: float = 30.0
    thr_min: float = 0.0
    thr_trim: float = 0.6
    thr_max: float = 1.0
    airspd_min: float | None = None  # FW_AIRSPD_MIN/TRIM/MAX (m/s); None: not known
    airspd_trim: float | None = None
    airspd_max: float | None = None

    def thrust_for(self, airspeed_mps: float, trim_mps: float) -> float:
        """The thrust that flies ``airspeed_mps`` level: the schedule about trim (FW_THR_* at
        FW_AIRSPD_*), clipped to FW_THR_MIN/MAX; ``trim_mps`` stands in for FW_AIRSPD_TRIM
        when the vehicle has not said."""
        lo, trim, hi = self.airspd_min, self.airspd_trim, self.airspd_max
        if lo is None or hi is None:
            return _clamp(self.thr_trim + THRUST_P * (airspeed_mps - trim_mps), self.thr_min, self.thr_max)
        v_trim = trim_mps if trim is None else trim
        if airspeed_mps >= v_trim:
            share = (airspeed_mps - v_trim) / max(hi - v_trim, 1e-6)
            return _clamp(self.thr_trim + share * (self.thr_max - self.thr_trim), self.thr_min, self.thr_max)
        share = (v_trim - airspeed_mps) / max(v_trim - lo, 1e-6)
        return _clamp(self.thr_trim - share * (self.thr_trim - self.thr_min), self.thr_min, self.thr_max)


def _clamp(x: float, lo: float, hi: float) -> float:
    return max(lo, min(hi, x))


def _frozen(integral: float, increment: float, output: float, lo: float, hi: float) -> float:
    """``integral + increment`` unless the output is on a limit and the increment pushes it on."""
    if (output >= hi and increment > 0.0) or (output <= lo and increment < 0.0):
        return integral
    return integral + increment


@dataclass
class SpeedHeightHold:
    limits: HoldLimits = field(default_factory=HoldLimits)
    speed_mps: float | None = None  # targets; None: hold what it has when first asked
    height_m: float | None = None  # above home
    _integral: float = 0.0  # m/s flown
    _climb_integral: float = 0.0  # m/s
    _height_model: float | None = None  # where the P loop alone would have brought the height
    _airspeed_f: float | None = None  # the low-passed airspeed
    _last_t: float | None = None

    def step(self, t_s: float, height_m: float, airspeed_mps: float) -> tuple[float, float]:
        """``(pitch rad, thrust 0..1)`` for the sample at vehicle time ``t_s``."""
        if self.height_m is None:
            self.height_m = height_m
        if self.speed_mps is None:
            self.speed_mps = airspeed_mps
        dt = 0.0 if self._last_t is None else _clamp(t_s - self._last_t, 0.0, MAX_DT_S)
        self._last_t = t_s
        if self._airspeed_f is None:
            self._airspeed_f = airspeed_mps
        self._airspeed_f += (airspeed_mps - self._airspeed_f) * (1.0 - math.exp(-dt / AIRSPEED_TAU_S))
        return self._pitch(dt, height_m, airspeed_mps), self._thrust(dt, self._airspeed_f)

    def _pitch(self, dt: float, height_m: float, airspeed_mps: float) -> float:
        lim = self.limits
        assert self.height_m is not None
        error = self.height_m - height_m
        if self._height_model is None:
            self._height_model = height_m
        model_climb = _clamp(CLIMB_GAIN * (self.height_m - self._height_model), -CLIMB_MAX_MPS, CLIMB_MAX_MPS)
        self._height_model += model_climb * dt
        lag = self._height_model - height_m
        v = max(airspeed_mps, 1.0)
        lo, hi = math.radians(lim.pitch_min_deg), math.radians(lim.pitch_max_deg)
        # The climb the pitch limits allow at this airspeed, within CLIMB_MAX_MPS.
        climb_lo = max(-CLIMB_MAX_MPS, v * math.sin(max(lo, -math.pi / 2)))
        climb_hi = min(CLIMB_MAX_MPS, v * math.sin(min(hi, math.pi / 2)))
        unclamped = CLIMB_GAIN * error + self._climb_integral
        self._climb_integral = _clamp(
            _frozen(self._climb_integral, CLIMB_I * lag * dt, unclamped, climb_lo, climb_hi),
            -CLIMB_I_LIMIT,
            CLIMB_I_LIMIT,
        )
        climb = _clamp(CLIMB_GAIN * error + self._climb_integral, climb_lo, climb_hi)
        return _clamp(math.asin(_clamp(climb / v, -1.0, 1.0)), lo, hi)

    def _thrust(self, dt: float, airspeed_mps: float) -> float:
        lim = self.limits
        assert self.speed_mps is not None
        error = self.speed_mps - airspeed_mps
        # The airspeed to fly may range over FW_AIRSPD_MIN..MAX (or +-SPEED_I_LIMIT about the target).
        lo = self.speed_mps - SPEED_I_LIMIT if lim.airspd_min is None else lim.airspd_min
        hi = self.speed_mps + SPEED_I_LIMIT if lim.airspd_max is None else lim.airspd_max
        unclamped = self.speed_mps + SPEED_P * error + self._integral
        self._integral = _clamp(
            _frozen(self._integral, SPEED_I * error * dt, unclamped, lo, hi), -SPEED_I_LIMIT, SPEED_I_LIMIT
        )
        fly = _clamp(self.speed_mps + SPEED_P * error + self._integral, lo, hi)
        trim = self.speed_mps if lim.airspd_trim is None else lim.airspd_trim
        return lim.thrust_for(fly, trim)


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
