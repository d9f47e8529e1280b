"""Lateral inner loops: bank setpoint shaping, turn-rate trim, bank -> aileron, sideslip -> rudder.

Signs (MAVLink/JSBSim body axes): bank ``phi`` + right wing down, yaw rate + clockwise,
sideslip ``beta`` + wind from the right. On the c172x ``fcs/aileron-cmd-norm`` + rolls right
and ``fcs/rudder-cmd-norm`` + drives beta +. Radians, seconds.
"""

import math
from dataclasses import dataclass
from functools import cached_property

import msgspec

from vehicles.kinematics import bank_for_yaw_rate, yaw_rate  # noqa: F401  (bank_for_yaw_rate re-exported)
from vehicles.limits import G_MPS2

from .control import clip, integrate, slew

# The coordinated-turn formulas live in vehicles.limits (MAVLink-sign faces in vehicles.kinematics);
# these names are kept for the loops' readers and tests.
coordinated_yaw_rate = yaw_rate  # heading rate (rad/s, + clockwise) of a level turn at bank phi (+ right)


@dataclass(frozen=True)
class LateralGains:
    """Gains of the lateral loops (c172x at 30–40 m/s TAS; see sim_bridge/README.md)."""

    roll_rate_radps: float = math.radians(20.0)  # bank setpoint slew, healthy side
    damaged_roll_rate_factor: float = 0.5  # slew factor when rolling toward the lower-limit side
    kp_bank: float = 2.5  # 1/s: roll-rate demand per rad of bank error
    max_roll_rate_radps: float = math.radians(45.0)
    kp_roll_rate: float = 1.2  # aileron per rad/s of roll-rate error (c172x: ~2 rad/s per unit aileron)
    ki_aileron: float = 0.1  # aileron per rad*s of bank error: the steady-turn aileron (rudder coupling)
    aileron_i_limit: float = 0.5
    aileron_i_window_rad: float = math.radians(4.0)
    kp_rudder: float = 2.0  # per rad of sideslip
    ki_rudder: float = 2.0  # per rad*s
    rudder_i_limit: float = 0.5
    ki_turn_rate: float = 0.2  # 1/s: bank trim per unit of bank-equivalent turn-rate error
    turn_trim_limit_rad: float = math.radians(6.0)
    turn_trim_window_rad: float = math.radians(2.0)  # trim only when bank tracks within this
    turn_trim_max_roll_rate_radps: float = math.radians(2.0)  # ... and the wings are not rolling


@dataclass(frozen=True)
class BankLimits:
    """Physical bank limits, both positive: ``left`` is roll -, ``right`` is roll +."""

    left_rad: float
    right_rad: float

    def clip(self, phi_rad: float) -> float:
        return clip(phi_rad, -self.left_rad, self.right_rad)

    @cached_property  # read every control tick; the limits are immutable
    def damaged_side(self) -> int:
        """+1 if the right side is limited harder, -1 if the left, 0 if symmetric."""
        if math.isclose(self.left_rad, self.right_rad):
            return 0
        return 1 if self.right_rad < self.left_rad else -1


class LateralState(msgspec.Struct, frozen=True, gc=False):
    bank_sp_rad: float = 0.0  # slewed bank setpoint (before turn trim)
    turn_trim_rad: float = 0.0  # integral: bank added so that the turn rate is g*tan(phi)/V
    aileron_i: float = 0.0  # bank-error integral: the aileron a steady turn needs
    rudder_i: float = 0.0


def slew_bank(target_rad: float, current_rad: float, limits: BankLimits, g: LateralGains, dt_s: float) -> float:
    """Rate-limit the bank setpoint; rolling toward the damaged side goes slower."""
    fast = g.roll_rate_radps
    slow = fast * g.damaged_roll_rate_factor
    side = limits.damaged_side
    rate_right = slow if side > 0 else fast  # increasing phi = rolling right
    rate_left = slow if side < 0 else fast
    return slew(target_rad, current_rad, rate_right, rate_left, dt_s)


def lateral_step(
    s: LateralState,
    bank_cmd_rad: float,
    limits: BankLimits,
    phi_rad: float,
    p_radps: float,
    beta_rad: float,
    psidot_radps: float,
    tas_mps: float,
    g: LateralGains,
    dt_s: float,
) -> tuple[LateralState, float, float]:
    """One tick of the lateral loops. Returns ``(state, aileron_norm, rudder_norm)``.

    ``bank_cmd_rad`` is the wanted bank, already clipped to ``limits``. The turn trim is an
    integral on the heading-rate error against ``g*tan(bank_cmd)/V`` (converted to bank by
    ``d(phi)/du = V*cos²(phi)/g``), so a bank command yields its coordinated turn rate even when
    the aircraft holds a little sideslip; it never pushes the bank past the physical limits.
    """
    bank_sp = slew_bank(limits.clip(bank_cmd_rad), s.bank_sp_rad, limits, g, dt_s)
    settled = (
        bank_sp == bank_cmd_rad
        and abs(bank_sp + s.turn_trim_rad - phi_rad) < g.turn_trim_window_rad
        and abs(p_radps) < g.turn_trim_max_roll_rate_radps
    )
    rate_error = coordinated_yaw_rate(bank_cmd_rad, tas_mps) - psidot_radps
    bank_error_equiv = rate_error * tas_mps * math.cos(phi_rad) ** 2 / G_MPS2
    trim = integrate(s.turn_trim_rad, bank_error_equiv, g.ki_turn_rate, dt_s, g.turn_trim_limit_rad, hold=not settled)
    phi_sp = limits.clip(bank_sp + trim)
    trim = phi_sp - bank_sp  # keep the integral consistent with what the limits allowed

    err = phi_sp - phi_rad
    # Integrate only near the setpoint: during a roll the error is the roll lag, not trim,
    # and winding it up is what overshoots the bank limit.
    aileron_i = integrate(
        s.aileron_i, err, g.ki_aileron, dt_s, g.aileron_i_limit, hold=abs(err) > g.aileron_i_window_rad
    )
    roll_ff = (bank_sp - s.bank_sp_rad) / dt_s  # the setpoint's own slew rate
    p_sp = clip(roll_ff + g.kp_bank * err, -g.max_roll_rate_radps, g.max_roll_rate_radps)
    aileron = clip(g.kp_roll_rate * (p_sp - p_radps) + aileron_i, -1.0, 1.0)

    rudder_i = integrate(s.rudder_i, -beta_rad, g.ki_rudder, dt_s, g.rudder_i_limit)
    rudder = clip(-g.kp_rudder * beta_rad + rudder_i, -1.0, 1.0)
    return LateralState(bank_sp, trim, aileron_i, rudder_i), aileron, rudder
