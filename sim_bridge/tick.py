"""The backend's control tick: :func:`sim_bridge.autopilot.autopilot_step` fused into one call.

Why a second spelling of the same laws: the JSBSim step it sits between costs ~10 µs, so one
tick (every 5th step) has ~50 µs of physics beside it, and the pure step (about 35 small calls,
five frozen Structs built, numpy scalars leaking in through ``np.tan``) cost 6–11 µs of it; the
bridge ran at ~0.7 of bare JSBSim. Here the same arithmetic runs in one frame on locals, in the
same order (so results are equal to rounding, see ``tests/sim_bridge/test_tick.py``), with the
gains and limits unpacked once.

:func:`autopilot_step` stays the definition: the loops are read, tuned and unit-tested there.
A change to them must be made here too; ``test_tick.py`` compares the two on random states,
gains, limits and targets, so one without the other fails.
"""

import math

from vehicles.limits import G_MPS2

from .autopilot import AutopilotState, Gains, Targets
from .c172x import _DEG, ELEVATOR_BIAS_RAD, ELEVATOR_DEG_RANGE, ELEVATOR_HYSTERESIS_RAD
from .lateral import BankLimits, LateralState
from .longitudinal import LongitudinalState

# c172x elevator scale (c172x.elevator_rad_from_norm; degrees then the file's own gain, in that
# order, so the product rounds the same) and hysteresis lead (c172x.backlash_inverse).
_ELEV_UP_DEG = ELEVATOR_DEG_RANGE[1]  # 0 <= norm
_ELEV_DOWN_DEG = -ELEVATOR_DEG_RANGE[0]  # norm < 0
_HALF_BAND = 0.5 * ELEVATOR_HYSTERESIS_RAD
_BACKLASH_TOL = 1e-6


class FusedTick:
    """One aircraft's inner loops as a stateful callable: ``tick(sensors...) -> surfaces``.

    ``backlash``: compensate the c172x elevator actuator (:func:`sim_bridge.c172x.elevator_command`);
    without it the elevator command is the loop's output (other airframes).
    """

    __slots__ = (
        "dt",
        "backlash",
        # targets
        "bank_target",
        "yaw_rate_target",
        "alt_target",
        "tas_target",
        # limits
        "left",
        "right",
        "slew_lo",
        "slew_hi",
        # lateral gains
        "kp_bank",
        "max_rr",
        "kp_rr",
        "ki_ail",
        "ail_lim",
        "ail_win",
        "ail_max_rr",
        "kp_rud",
        "ki_rud",
        "rud_lim",
        "ki_coord",
        "coord_err_lim",
        "coord_lim",
        "settled_win",
        "settled_max_rr",
        "roll_rate",
        "damaged_factor",
        # longitudinal gains
        "kp_alt",
        "max_climb",
        "max_sink",
        "alpha_margin",
        "kp_climb",
        "ki_climb",
        "climb_lim",
        "pitch_min",
        "pitch_max",
        "kp_pitch",
        "ki_pitch",
        "kd_pitch",
        "pitch_lim",
        "kp_v",
        "ki_v",
        "v_lim",
        # state
        "bank_sp",
        "beta_sp",
        "aileron_i",
        "rudder_i",
        "pitch_trim",
        "throttle_trim",
        "climb_i",
        "pitch_i",
        "airspeed_i",
    )

    def __init__(
        self, state: AutopilotState, targets: Targets, limits: BankLimits, gains: Gains, dt_s: float, backlash: bool
    ):
        self.dt = dt_s
        self.backlash = backlash
        lat, lon = gains.lateral, gains.longitudinal
        self.kp_bank, self.max_rr, self.kp_rr = lat.kp_bank, lat.max_roll_rate_radps, lat.kp_roll_rate
        self.ki_ail, self.ail_lim, self.ail_win = lat.ki_aileron, lat.aileron_i_limit, lat.aileron_i_window_rad
        self.kp_rud, self.ki_rud, self.rud_lim = lat.kp_rudder, lat.ki_rudder, lat.rudder_i_limit
        self.ail_max_rr = lat.aileron_i_max_roll_rate_radps
        self.ki_coord, self.coord_lim = lat.ki_coordination, lat.coordination_limit_rad
        self.coord_err_lim = lat.coordination_error_limit_rad
        self.settled_win, self.settled_max_rr = lat.settled_window_rad, lat.settled_max_roll_rate_radps
        self.roll_rate, self.damaged_factor = lat.roll_rate_radps, lat.damaged_roll_rate_factor
        self.kp_alt, self.max_climb, self.max_sink = lon.kp_altitude, lon.max_climb_mps, lon.max_sink_mps
        self.kp_climb, self.ki_climb, self.climb_lim = lon.kp_climb, lon.ki_climb, lon.climb_i_limit_rad
        self.alpha_margin = lon.alpha_margin_rad
        self.pitch_min, self.pitch_max = lon.pitch_min_rad, lon.pitch_max_rad
        self.kp_pitch, self.ki_pitch, self.kd_pitch = lon.kp_pitch, lon.ki_pitch, lon.kd_pitch
        self.pitch_lim = lon.pitch_i_limit
        self.kp_v, self.ki_v, self.v_lim = lon.kp_airspeed, lon.ki_airspeed, lon.airspeed_i_limit
        self.state = state
        self.set_targets(targets)
        self.set_limits(limits)

    # -- what changes between ticks (commands, damage), and the state for tests ------------------

    def set_targets(self, t: Targets) -> None:
        self.bank_target, self.yaw_rate_target = t.bank_rad, t.yaw_rate_radps
        self.alt_target, self.tas_target = t.alt_m, t.tas_mps

    def set_limits(self, limits: BankLimits) -> None:
        self.left, self.right = limits.left_rad, limits.right_rad
        # lateral.slew_bank: rolling toward the lower-limit side goes slower.
        fast = self.roll_rate
        slow = fast * self.damaged_factor
        side = limits.damaged_side
        rate_right = slow if side > 0 else fast
        rate_left = slow if side < 0 else fast
        self.slew_lo, self.slew_hi = -rate_left * self.dt, rate_right * self.dt

    @property
    def state(self) -> AutopilotState:
        return AutopilotState(
            LateralState(self.bank_sp, self.beta_sp, self.aileron_i, self.rudder_i),
            LongitudinalState(self.pitch_trim, self.throttle_trim, self.climb_i, self.pitch_i, self.airspeed_i),
        )

    @state.setter
    def state(self, s: AutopilotState) -> None:
        lat, lon = s.lateral, s.longitudinal
        self.bank_sp, self.beta_sp, self.aileron_i, self.rudder_i = (
            lat.bank_sp_rad,
            lat.beta_sp_rad,
            lat.aileron_i,
            lat.rudder_i,
        )
        self.pitch_trim, self.throttle_trim = lon.pitch_trim_rad, lon.throttle_trim
        self.climb_i, self.pitch_i, self.airspeed_i = lon.climb_i, lon.pitch_i, lon.airspeed_i

    # -- the tick ----------------------------------------------------------------------------

    def __call__(
        self,
        phi: float,
        theta: float,
        p: float,
        q: float,
        beta: float,
        psidot: float,
        tas: float,
        alt: float,
        climb: float,
        pitch_trim_norm: float = 0.0,
        elevator_pos_rad: float = 0.0,
    ) -> tuple[float, float, float, float]:
        """One tick of ``dt`` s from the :class:`sim_bridge.autopilot.Sensors` values (same order
        and units) and, with ``backlash``, the trimmer's pitch trim and the elevator position.
        Returns ``(aileron, elevator_cmd, rudder, throttle)``, normalised JSBSim commands."""
        dt = self.dt
        lo, hi = -self.left, self.right

        # autopilot.bank_command, then lateral_step's own clip (idempotent).
        yr = self.yaw_rate_target
        cmd = self.bank_target if yr is None else -math.atan(-yr * tas / G_MPS2)
        cmd = lo if cmd < lo else hi if cmd > hi else cmd

        # lateral.slew_bank
        prev_sp = self.bank_sp
        d = cmd - prev_sp
        slo, shi = self.slew_lo, self.slew_hi
        bank_sp = prev_sp + (slo if d < slo else shi if d > shi else d)

        err = bank_sp - phi
        self.bank_sp = bank_sp

        # coordination: the sideslip setpoint integrates the heading-rate error against
        # g*tan(phi)/V (as bank), only while the bank is settled
        arrived = bank_sp == cmd
        if arrived and abs(err) < self.settled_win and abs(p) < self.settled_max_rr:
            rate_error = G_MPS2 * math.tan(phi) / tas - psidot
            x = rate_error * tas * math.cos(phi) ** 2 / G_MPS2
            lim = self.coord_err_lim
            x = -lim if x < -lim else lim if x > lim else x
            x = self.beta_sp + self.ki_coord * -x * dt
            lim = self.coord_lim
            self.beta_sp = -lim if x < -lim else lim if x > lim else x

        # bank -> roll rate -> aileron; the bank-error integral once the setpoint has arrived
        # and the wings are near it or not rolling
        ail_i = self.aileron_i
        if arrived and not (abs(err) > self.ail_win and abs(p) > self.ail_max_rr):
            x = ail_i + self.ki_ail * err * dt
            lim = self.ail_lim
            ail_i = -lim if x < -lim else lim if x > lim else x
            self.aileron_i = ail_i
        x = (bank_sp - prev_sp) / dt + self.kp_bank * err
        lim = self.max_rr
        p_sp = -lim if x < -lim else lim if x > lim else x
        x = self.kp_rr * (p_sp - p) + ail_i
        aileron = -1.0 if x < -1.0 else 1.0 if x > 1.0 else x

        # sideslip -> rudder, about the coordination setpoint
        beta_err = self.beta_sp - beta
        x = self.rudder_i + self.ki_rud * beta_err * dt
        lim = self.rud_lim
        rud_i = -lim if x < -lim else lim if x > lim else x
        self.rudder_i = rud_i
        x = self.kp_rud * beta_err + rud_i
        rudder = -1.0 if x < -1.0 else 1.0 if x > 1.0 else x

        # altitude -> climb -> pitch -> elevator
        x = self.kp_alt * (self.alt_target - alt)
        lim = self.max_climb
        climb_sp = -self.max_sink if x < -self.max_sink else lim if x > lim else x
        climb_err = climb_sp - climb
        x = self.climb_i + self.ki_climb * climb_err * dt
        lim = self.climb_lim
        climb_i = -lim if x < -lim else lim if x > lim else x
        self.climb_i = climb_i
        # longitudinal's turn feed-forward: the alpha margin times (load factor - 1)
        c = math.cos(phi)
        turn_ff = self.alpha_margin * (1.0 / (c if c > 0.5 else 0.5) - 1.0)
        x = self.pitch_trim + turn_ff + self.kp_climb * climb_err + climb_i
        theta_sp = self.pitch_min if x < self.pitch_min else self.pitch_max if x > self.pitch_max else x
        pitch_err = theta_sp - theta
        x = self.pitch_i + self.ki_pitch * pitch_err * dt
        lim = self.pitch_lim
        pitch_i = -lim if x < -lim else lim if x > lim else x
        self.pitch_i = pitch_i
        x = -(self.kp_pitch * pitch_err + pitch_i) + self.kd_pitch * q
        elevator = -1.0 if x < -1.0 else 1.0 if x > 1.0 else x

        # airspeed -> throttle, integral held while the throttle is saturated
        v_err = self.tas_target - tas
        thr_trim, kp_v, v_i = self.throttle_trim, self.kp_v, self.airspeed_i
        raw = thr_trim + kp_v * v_err + v_i
        if not ((raw >= 1.0 and v_err > 0) or (raw <= 0.0 and v_err < 0)):
            x = v_i + self.ki_v * v_err * dt
            lim = self.v_lim
            v_i = -lim if x < -lim else lim if x > lim else x
            self.airspeed_i = v_i
        x = thr_trim + kp_v * v_err + v_i
        throttle = 0.0 if x < 0.0 else 1.0 if x > 1.0 else x

        if self.backlash:  # c172x.elevator_command
            x = elevator + pitch_trim_norm
            n = -1.0 if x < -1.0 else 1.0 if x > 1.0 else x
            want = n * _ELEV_UP_DEG * _DEG if n >= 0.0 else n * _ELEV_DOWN_DEG * _DEG
            actual = elevator_pos_rad - ELEVATOR_BIAS_RAD
            if want > actual + _BACKLASH_TOL:
                want += _HALF_BAND
            elif want < actual - _BACKLASH_TOL:
                want -= _HALF_BAND
            n = want / ((_ELEV_UP_DEG if want >= 0.0 else _ELEV_DOWN_DEG) * _DEG)
            elevator = (-1.0 if n < -1.0 else 1.0 if n > 1.0 else n) - pitch_trim_norm
        return aileron, elevator, rudder, throttle
