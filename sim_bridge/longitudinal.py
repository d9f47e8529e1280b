"""Longitudinal inner loops: altitude -> climb rate -> pitch -> elevator, airspeed -> throttle.

Signs: pitch ``theta`` + nose up, ``q`` + nose up, climb + up; on the c172x
``fcs/elevator-cmd-norm`` + is trailing edge down (nose down). Metres, seconds, radians.
"""

import math
from dataclasses import dataclass

import msgspec

from .control import clip, integrate


@dataclass(frozen=True)
class LongitudinalGains:
    # Angle of attack above zero lift at trim (rad; measured per airframe, sim_bridge.identify):
    # a bank phi needs 1/cos(phi) of the lift, so the pitch setpoint leads by that much more
    # alpha instead of waiting for the altitude loop to see the sink.
    alpha_margin_rad: float = 0.1
    kp_altitude: float = 0.25  # (m/s climb) per m of altitude error
    max_climb_mps: float = 2.5
    max_sink_mps: float = 2.5
    kp_climb: float = 0.05  # rad of pitch per m/s of climb error (0.03 let a J3Cub sink 2.9 m rolling in)
    ki_climb: float = 0.04  # rad per m of climb error (integral of m/s)
    climb_i_limit_rad: float = math.radians(10.0)
    pitch_min_rad: float = math.radians(-10.0)
    pitch_max_rad: float = math.radians(15.0)
    kp_pitch: float = 3.0  # elevator per rad of pitch error
    ki_pitch: float = 2.0
    kd_pitch: float = 1.0  # elevator per rad/s of pitch rate (damping)
    pitch_i_limit: float = 0.5
    # Throttle per m/s, and its integral. The c172x's speed mode is almost undamped on the back
    # of the drag curve (30 m/s in a bank): 0.08 / 0.04 overshot a 3 m/s step by 85% and rang with
    # an 18 s period, and any outer loop on airspeed (a PX4 agent's thrust hold, the ground-speed
    # hold in wind) then drove it into a throttle limit cycle of +-2.5 m/s. 0.15 / 0.015 overshoots
    # 20% and settles.
    kp_airspeed: float = 0.15
    ki_airspeed: float = 0.015
    airspeed_i_limit: float = 0.6


class LongitudinalState(msgspec.Struct, frozen=True, gc=False):
    pitch_trim_rad: float = 0.0  # pitch at trim (feed-forward for the climb loop)
    throttle_trim: float = 0.5
    climb_i: float = 0.0
    pitch_i: float = 0.0
    airspeed_i: float = 0.0


def longitudinal_step(
    s: LongitudinalState,
    alt_cmd_m: float,
    tas_cmd_mps: float,
    alt_m: float,
    climb_mps: float,
    theta_rad: float,
    q_radps: float,
    tas_mps: float,
    phi_rad: float,
    g: LongitudinalGains,
    dt_s: float,
) -> tuple[LongitudinalState, float, float]:
    """One tick of the longitudinal loops. Returns ``(state, elevator_norm, throttle_norm)``.

    The elevator output is added to the trim the JSBSim trimmer left in ``fcs/pitch-trim-cmd-norm``.
    """
    climb_sp = clip(g.kp_altitude * (alt_cmd_m - alt_m), -g.max_sink_mps, g.max_climb_mps)
    climb_err = climb_sp - climb_mps
    climb_i = integrate(s.climb_i, climb_err, g.ki_climb, dt_s, g.climb_i_limit_rad)
    load_factor = 1.0 / max(math.cos(phi_rad), 0.5)
    turn_ff = g.alpha_margin_rad * (load_factor - 1.0)
    theta_sp = clip(s.pitch_trim_rad + turn_ff + g.kp_climb * climb_err + climb_i, g.pitch_min_rad, g.pitch_max_rad)

    pitch_err = theta_sp - theta_rad
    pitch_i = integrate(s.pitch_i, pitch_err, g.ki_pitch, dt_s, g.pitch_i_limit)
    elevator = clip(-(g.kp_pitch * pitch_err + pitch_i) + g.kd_pitch * q_radps, -1.0, 1.0)

    v_err = tas_cmd_mps - tas_mps
    raw = s.throttle_trim + g.kp_airspeed * v_err + s.airspeed_i
    saturated = (raw >= 1.0 and v_err > 0) or (raw <= 0.0 and v_err < 0)
    airspeed_i = integrate(s.airspeed_i, v_err, g.ki_airspeed, dt_s, g.airspeed_i_limit, hold=saturated)
    throttle = clip(s.throttle_trim + g.kp_airspeed * v_err + airspeed_i, 0.0, 1.0)
    return LongitudinalState(s.pitch_trim_rad, s.throttle_trim, climb_i, pitch_i, airspeed_i), elevator, throttle
