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
    """Gains of the lateral loops. The per-surface ones (``kp_roll_rate``, ``ki_aileron``,
    ``kp_rudder``, ``ki_rudder``) are derived per airframe by :mod:`sim_bridge.tuning`; these
    defaults are the c172x's at 33 m/s. The others are per rad of bank and shared."""

    roll_rate_radps: float = math.radians(20.0)  # bank setpoint slew, healthy side
    damaged_roll_rate_factor: float = 0.5  # slew factor when rolling toward the lower-limit side
    kp_bank: float = 3.5  # 1/s: roll-rate demand per rad of bank error (2.5 overshot a limit by 2.4°)
    max_roll_rate_radps: float = math.radians(45.0)
    kp_roll_rate: float = 1.2  # aileron per rad/s of roll-rate error (c172x: ~2 rad/s per unit aileron)
    ki_aileron: float = 1.5  # aileron per rad*s of bank error: the steady-turn aileron (zero bank error)
    aileron_i_limit: float = 0.5
    aileron_i_window_rad: float = math.radians(4.0)  # integrate inside this, or when not rolling
    aileron_i_max_roll_rate_radps: float = math.radians(3.0)
    kp_rudder: float = 2.0  # per rad of sideslip error (sign: which way the airframe's rudder drives beta)
    ki_rudder: float = 2.0  # per rad*s
    rudder_i_limit: float = 0.5
    ki_coordination: float = 0.3  # 1/s: sideslip setpoint per rad of bank-equivalent turn-rate error
    coordination_error_limit_rad: float = math.radians(0.5)  # a roll's yaw lag is not a trim error
    coordination_limit_rad: float = math.radians(6.0)
    settled_window_rad: float = math.radians(2.0)  # trim coordination only when bank tracks within this
    settled_max_roll_rate_radps: float = math.radians(2.0)  # ... and the wings are not rolling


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
    bank_sp_rad: float = 0.0  # slewed bank setpoint
    beta_sp_rad: float = 0.0  # integral: the sideslip at which the turn rate is g*tan(phi)/V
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

    ``bank_cmd_rad`` is the wanted bank, already clipped to ``limits``. The bank loop tracks
    it exactly (a bank-error integral), so a bank limit is the bank flown. The turn then has its
    coordinated rate ``g*tan(phi)/V`` when nothing pushes sideways; what does (prop wash, torque,
    an airframe's sideslip at zero lateral force) is trimmed by the rudder: the sideslip
    setpoint integrates the heading-rate error against ``g*tan(phi_measured)/V`` (converted to
    bank by ``d(phi)/du = V*cos²(phi)/g``) while the bank is settled. Trimming bank instead
    (the old way) made bank and limit differ by the trim, and beat against the bank loop.
    """
    bank_sp = slew_bank(limits.clip(bank_cmd_rad), s.bank_sp_rad, limits, g, dt_s)
    err = bank_sp - phi_rad
    settled = (
        bank_sp == bank_cmd_rad and abs(err) < g.settled_window_rad and abs(p_radps) < g.settled_max_roll_rate_radps
    )
    rate_error = coordinated_yaw_rate(phi_rad, tas_mps) - psidot_radps
    bank_error_equiv = clip(
        rate_error * tas_mps * math.cos(phi_rad) ** 2 / G_MPS2,
        -g.coordination_error_limit_rad,
        g.coordination_error_limit_rad,
    )
    # Turning slower than coordinated (rate_error > 0 in a right turn) wants the nose further
    # into the turn: sideslip toward -sign(phi) ... for either turn direction that is -rate_error.
    beta_sp = integrate(
        s.beta_sp_rad, -bank_error_equiv, g.ki_coordination, dt_s, g.coordination_limit_rad, hold=not settled
    )

    # Integrate once the setpoint has arrived, near it or once the wings stop rolling: during
    # a roll the error is the roll lag, not trim, and winding it up overshoots the bank limit.
    rolling = abs(err) > g.aileron_i_window_rad and abs(p_radps) > g.aileron_i_max_roll_rate_radps
    aileron_i = integrate(
        s.aileron_i, err, g.ki_aileron, dt_s, g.aileron_i_limit, hold=bank_sp != bank_cmd_rad or rolling
    )
    roll_ff = (bank_sp - s.bank_sp_rad) / dt_s  # the setpoint's own slew rate
    p_sp = clip(roll_ff + g.kp_bank * err, -g.max_roll_rate_radps, g.max_roll_rate_radps)
    aileron = clip(g.kp_roll_rate * (p_sp - p_radps) + aileron_i, -1.0, 1.0)

    beta_err = beta_sp - beta_rad
    rudder_i = integrate(s.rudder_i, beta_err, g.ki_rudder, dt_s, g.rudder_i_limit)
    rudder = clip(g.kp_rudder * beta_err + rudder_i, -1.0, 1.0)
    return LateralState(bank_sp, beta_sp, aileron_i, rudder_i), aileron, rudder
