"""Inner-loop gains from an airframe's measured response (:class:`sim_bridge.identify.Response`).

The rule: every airframe gets the same closed-loop dynamics, placed where the c172x's
hand-tuned loops put them (those loops were verified by its turn, hold and swarm tests, and
``Response`` of the c172x at 33 m/s, 600 m was measured with the same code). Per loop:

- roll rate, plant ``p' = Lp*p + La*da``, P gain ``k``: the static loop gain ``La*k/|Lp|`` (roll
  rate the aileron's steady response gives per unit of roll-rate error) held at the c172x's
  ``ROLL_LOOP``, so the closed-loop roll pole ``|Lp|*(1 + ROLL_LOOP)`` is a fixed multiple of the
  airframe's own roll mode and the bank stiffness against the airframe's own rolling moments
  (overbanking, torque) matches. Placing the pole at one absolute value instead starved the
  heavily damped J3Cub of aileron (it then wandered 2° about a held bank). The gain is capped
  at half the discrete stability limit of the 24 Hz loop, ``(1 + a)/(1 - a)`` with
  ``a = exp(-|Lp|*T)``;
- bank: the outer loops (bank -> roll rate, setpoint slew, turn trim) are per rad of bank, not
  per unit of surface, and stay as they are; the bank-error integral scales with ``k``;
- sideslip -> rudder: loop gain ``kp*Kb`` (``Kb``: steady sideslip per unit rudder) held at the
  c172x's, sign included (which way a rudder drives sideslip is the airframe's);
- pitch, plant ``q' = Mq*q + Ma*alpha + Me*de``: stiffness ``|Me|*kp`` at ``PITCH_STIFFNESS``
  plus whatever the airframe lacks (``Ma > 0``: statically unstable, e.g. the Camel), damping
  ``|Mq| + |Me|*kd`` at ``PITCH_DAMPING`` (at least half from the loop), integral in the
  c172x's ratio to ``kp``;
- airspeed -> throttle: loop gain ``kp*Xt`` (``Xt``: m/s² per unit throttle) at the c172x's.

Gains outside the clip bounds mean an airframe the loops cannot fly as measured; they are
clipped, and the accuracy figures (``mission aircraft``) say how well it then flies.
"""

import math
from dataclasses import replace

from .autopilot import Gains
from .identify import Response

# The c172x at 33 m/s TAS, 600 m (see the module docstring): Lp -2.06 1/s, La 2.24 rad/s² per
# aileron, Kb 0.155 rad per rudder, Mq ~0, Me -2.78 rad/s² per elevator, Xt 0.43 m/s² per throttle;
# with its hand-tuned gains (1.2, 2.0, 3.0/2.0/1.0, 0.15/0.015) those give:
ROLL_LOOP = 1.3  # La*k/|Lp|
CONTROL_PERIOD_S = 1.0 / 24.0  # the backend's default control rate
RUDDER_LOOP = 0.31  # rad of rudder-driven sideslip per rad of sideslip error
PITCH_STIFFNESS = 8.3  # 1/s²
PITCH_DAMPING = 2.8  # 1/s
PITCH_KI_RATIO = 2.0 / 3.0
AIRSPEED_LOOP = 0.0645  # 1/s (0.15 throttle per m/s; see LongitudinalGains.kp_airspeed)
AIRSPEED_KI_RATIO = 0.1
AILERON_KI_RATIO = 1.5 / 1.2  # bank-error integral zero at 0.5 rad/s, a fifth of the bank loop


def _clip(x: float, lo: float, hi: float) -> float:
    return min(max(x, lo), hi)


def gains_from_response(r: Response, base: Gains | None = None) -> Gains:
    """Loop gains for the airframe whose response at trim is ``r`` (other fields from ``base``)."""
    base = base or Gains()
    la = max(abs(r.roll_authority), 1e-3)
    lp = max(-r.roll_damping, 0.5)  # an undamped fit (noise) still gets a finite gain
    a = math.exp(-lp * CONTROL_PERIOD_S)
    loop = min(ROLL_LOOP, 0.5 * (1.0 + a) / (1.0 - a))
    k_roll = _clip(loop * lp / la, 0.05, 3.0)
    kb = r.sideslip_per_rudder if abs(r.sideslip_per_rudder) > 1e-3 else 1e-3
    k_rudder = math.copysign(_clip(RUDDER_LOOP / abs(kb), 0.2, 8.0), kb)
    me = max(abs(r.pitch_authority), 1e-3)
    kp_pitch = _clip((PITCH_STIFFNESS + max(r.pitch_stiffness, 0.0)) / me, 0.1, 8.0)
    kd_pitch = _clip(max(PITCH_DAMPING - max(-r.pitch_damping, 0.0), PITCH_DAMPING / 2.0) / me, 0.02, 3.0)
    xt = max(r.speed_authority, 1e-3)
    kp_speed = _clip(AIRSPEED_LOOP / xt, 0.02, 0.5)
    lateral = replace(
        base.lateral,
        kp_roll_rate=k_roll,
        ki_aileron=k_roll * AILERON_KI_RATIO,
        kp_rudder=k_rudder,
        ki_rudder=k_rudder,
    )
    longitudinal = replace(
        base.longitudinal,
        kp_pitch=kp_pitch,
        ki_pitch=kp_pitch * PITCH_KI_RATIO,
        kd_pitch=kd_pitch,
        kp_airspeed=kp_speed,
        alpha_margin_rad=_clip(r.alpha_margin_rad, 0.0, 0.3),
        ki_airspeed=kp_speed * AIRSPEED_KI_RATIO,
    )
    return Gains(lateral, longitudinal)


def describe(g: Gains) -> dict[str, float]:
    """The derived per-airframe gains by name (the survey's table, ``mission aircraft --json``)."""
    lat, lon = g.lateral, g.longitudinal
    return {
        "kp_roll_rate": lat.kp_roll_rate,
        "ki_aileron": lat.ki_aileron,
        "kp_rudder": lat.kp_rudder,
        "kp_pitch": lon.kp_pitch,
        "ki_pitch": lon.ki_pitch,
        "kd_pitch": lon.kd_pitch,
        "kp_airspeed": lon.kp_airspeed,
        "alpha_margin_rad": lon.alpha_margin_rad,
    }
