"""JSBSim fixed-wing physics backend (the ``jsbsim`` backend of the vehicle endpoint).

A c172x from the jsbsim wheel, trimmed at the scenario's position, heading, altitude and
airspeed, flown by our own inner loops (:mod:`sim_bridge.autopilot`): the built-in c172x
autopilot is left off (its airspeed hold does nothing and its bank is capped at 30°, docs/guides/jsbsim.md).
Physical bank limits, asymmetric for a damaged aileron, are imposed by our autopilot, and the
damaged side also rolls slower; a clipped aileron alone would not limit steady bank.

Not self-pacing: ``step(dt_s)`` advances simulated time as fast as the CPU allows. The
endpoint paces to wall clock x time scale (:class:`vehicles.clock.ScaledClock`).

Airspeed is true airspeed throughout (commands and telemetry), because the guidance maths
(``u = g*tan(phi)/V``, radius ``V/|u|``) is about the speed through the air mass.
"""

import math
from itertools import repeat

import jsbsim  # after .quiet, which sets JSBSIM_DEBUG before the first import  # noqa: E402

from vehicles.backend import BackendState, InitialState
from vehicles.limits import wrap_scalar

from . import airframes, c172x, tuning
from .airframes import FT_M
from .autopilot import AutopilotState, Gains, Targets
from .errors import SimulatorError
from .gusts import ScenarioGusts
from .identify import identify_cached
from .lateral import BankLimits, LateralGains, LateralState
from .longitudinal import LongitudinalState
from .quiet import silence_jsbsim
from .tick import FusedTick

JSBSIM_MILSPEC = 3  # atmosphere/turb-type: ttMilspec (FGWinds.h enum; settled by a null test), not used:
# FGWinds takes the altitude above sea level, so JSBSim's milspec is not the low-altitude model (sim_bridge.gusts)
_GUST_PROPS = ("atmosphere/gust-north-fps", "atmosphere/gust-east-fps", "atmosphere/gust-down-fps")

KT_MPS = 1852.0 / 3600.0

C172X_TAS_RANGE_MPS = c172x.TAS_RANGE_MPS

# Properties read every control tick or telemetry call (JSBSim units; converted in one place).
_READ = {
    "phi": "attitude/phi-rad",
    "theta": "attitude/theta-rad",
    "psi": "attitude/psi-rad",
    "p": "velocities/p-rad_sec",
    "q": "velocities/q-rad_sec",
    "r": "velocities/r-rad_sec",
    "psidot": "velocities/psidot-rad_sec",
    "beta": "aero/beta-rad",
    "vt_fps": "velocities/vtrue-fps",
    "vg_fps": "velocities/vg-fps",
    "vn_fps": "velocities/v-north-fps",
    "ve_fps": "velocities/v-east-fps",
    "vd_fps": "velocities/v-down-fps",
    "h_ft": "position/h-sl-ft",
    "lat": "position/lat-geod-deg",
    "lon": "position/long-gc-deg",
    "throttle": "fcs/throttle-cmd-norm",
    "elevator_pos": "fcs/elevator-pos-rad",
    "pitch_trim": "fcs/pitch-trim-cmd-norm",
}
# What state() reads, in the order it unpacks them.
_STATE_ORDER = (
    "phi",
    "theta",
    "psi",
    "p",
    "q",
    "r",
    "vt_fps",
    "vg_fps",
    "vn_fps",
    "ve_fps",
    "vd_fps",
    "h_ft",
    "lat",
    "lon",
    "throttle",
)
_WRITE = {
    "aileron": "fcs/aileron-cmd-norm",
    "elevator": "fcs/elevator-cmd-norm",
    "rudder": "fcs/rudder-cmd-norm",
    "throttle": "fcs/throttle-cmd-norm",
}


def _check_initial(
    initial: InitialState, tas_range_mps: tuple[float, float] = C172X_TAS_RANGE_MPS, aircraft: str = "c172x"
) -> None:
    for name in (
        "lat_deg",
        "lon_deg",
        "alt_m",
        "origin_alt_m",
        "yaw_rad",
        "airspeed_mps",
        "bank_left_limit_rad",
        "bank_right_limit_rad",
    ):
        value = getattr(initial, name)
        if not math.isfinite(value):
            raise SimulatorError(f"JSBSim backend: initial {name} must be finite, got {value!r}")
    if not all(math.isfinite(w) for w in initial.wind_ne_mps) or len(initial.wind_ne_mps) != 2:
        raise SimulatorError(f"JSBSim backend: wind_ne_mps must be two finite numbers, got {initial.wind_ne_mps!r}")
    lo, hi = tas_range_mps
    if not lo <= initial.airspeed_mps <= hi:
        raise SimulatorError(
            f"JSBSim backend: airspeed {initial.airspeed_mps:g} m/s is outside the {aircraft}'s range "
            f"{lo:g}..{hi:g} m/s (true airspeed)"
        )
    if initial.alt_m - initial.origin_alt_m < 20.0:
        raise SimulatorError(
            f"JSBSim backend: altitude {initial.alt_m - initial.origin_alt_m:g} m above the origin is too low "
            "to start airborne (need >= 20 m)"
        )
    _check_limits(initial.bank_left_limit_rad, initial.bank_right_limit_rad)


def _check_limits(left_rad: float, right_rad: float) -> None:
    for side, v in (("left", left_rad), ("right", right_rad)):
        if not (math.isfinite(v) and 0.0 < v <= math.radians(60.0)):
            raise SimulatorError(
                f"JSBSim backend: bank {side} limit must be in (0, 60] degrees, got {math.degrees(v):g}"
            )


def _c172x_aileron_setter(set_aileron, pm):
    left_pos = pm.get_node("fcs/left-aileron-pos-rad").get_double_value
    command = c172x.aileron_command

    def set_compensated(aileron_norm: float) -> None:
        set_aileron(command(aileron_norm, left_pos()))

    return set_compensated


class JSBSimBackend:
    """A trimmed JSBSim c172x behind the :class:`vehicles.backend.PhysicsBackend` protocol.

    Options (keyword): ``aircraft`` ("c172x"), ``jsbsim_rate_hz`` (120), ``control_rate_hz``
    (24; a divisor of the JSBSim rate), ``damaged_roll_rate_factor`` (0.5: bank slew toward the
    lower-limit side relative to the healthy side), ``roll_rate_dps`` (20), ``gains``
    (:class:`sim_bridge.autopilot.Gains`), ``wind_ne_mps`` (overrides ``initial.wind_ne_mps``).
    """

    def __init__(
        self,
        initial: InitialState,
        *,
        aircraft: str = "c172x",
        jsbsim_rate_hz: float = 120.0,
        control_rate_hz: float = 24.0,
        damaged_roll_rate_factor: float | None = None,
        roll_rate_dps: float | None = None,
        gains: Gains | None = None,
        wind_ne_mps: tuple[float, float] | None = None,
        **unknown,
    ):
        if unknown:
            raise SimulatorError(f"JSBSim backend: unknown option(s) {', '.join(sorted(unknown))}")
        if wind_ne_mps is not None:
            initial = InitialState(**{**initial.__dict__, "wind_ne_mps": tuple(wind_ne_mps)})
        if aircraft == "c172x":
            self._tas_range = C172X_TAS_RANGE_MPS
        else:
            _check_initial(initial, (0.0, math.inf), aircraft)
            # One line why not: a jet, a twin, a glider, not in the wheel, or refused by the
            # survey (sim_bridge/airframes.json); the trim at the scenario state (below) is the
            # final word on the speed, the table's range bounds later airspeed commands.
            lo, hi = airframes.envelope(aircraft, round(initial.alt_m, -1), round(initial.origin_alt_m, -1))
            v = initial.airspeed_mps
            if not lo <= v <= hi:
                raise SimulatorError(
                    f"JSBSim backend: {aircraft} does not trim at {v:g} m/s: it trims {lo:g}..{hi:g} m/s "
                    "(true airspeed; see `mission aircraft`)"
                )
            self._tas_range = (lo, hi)
        _check_initial(initial, self._tas_range, aircraft)
        ratio = jsbsim_rate_hz / control_rate_hz
        if not (ratio >= 1.0 and abs(ratio - round(ratio)) < 1e-9):
            raise SimulatorError(
                f"JSBSim backend: control_rate_hz {control_rate_hz:g} must divide jsbsim_rate_hz {jsbsim_rate_hz:g}"
            )
        lat_over = {}
        if damaged_roll_rate_factor is not None:
            if not 0.05 <= damaged_roll_rate_factor <= 1.0:
                raise SimulatorError(
                    f"JSBSim backend: damaged_roll_rate_factor must be in [0.05, 1], got {damaged_roll_rate_factor:g}"
                )
            lat_over["damaged_roll_rate_factor"] = float(damaged_roll_rate_factor)
        if roll_rate_dps is not None:
            if not 1.0 <= roll_rate_dps <= 90.0:
                raise SimulatorError(f"JSBSim backend: roll_rate_dps must be in [1, 90], got {roll_rate_dps:g}")
            lat_over["roll_rate_radps"] = math.radians(roll_rate_dps)
        self._initial = initial
        self._dt_jsbsim = 1.0 / jsbsim_rate_hz
        self._steps_per_tick = int(round(ratio))
        self._dt_control = self._dt_jsbsim * self._steps_per_tick
        self._limits = BankLimits(initial.bank_left_limit_rad, initial.bank_right_limit_rad)
        self.log = silence_jsbsim()
        self._aircraft = aircraft
        self._fdm = airframes.load_model(aircraft, self._dt_jsbsim)
        self._trim()
        self._turbulence()
        if gains is None:  # from the airframe itself, measured at this trim (sim_bridge.tuning)
            gains = tuning.gains_from_response(
                identify_cached(aircraft, initial.airspeed_mps, initial.alt_m, initial.origin_alt_m)
            )
        if lat_over:
            gains = Gains(LateralGains(**{**gains.lateral.__dict__, **lat_over}), gains.longitudinal)
        self._gains = gains
        pm = self._fdm.get_property_manager()
        self._r = {k: pm.get_node(v) for k, v in _READ.items()}
        self._w = {k: pm.get_node(v) for k, v in _WRITE.items()}
        # Bound accessors for the per-tick path (saves dict and attribute look-ups 24x per sim-s).
        r, w = self._r, self._w
        self._tick_get = tuple(
            r[k].get_double_value
            for k in (
                "phi",
                "theta",
                "p",
                "q",
                "beta",
                "psidot",
                "vt_fps",
                "h_ft",
                "vd_fps",
                "elevator_pos",
            )
        )
        self._tick_set = tuple(w[k].set_double_value for k in ("aileron", "elevator", "rudder", "throttle"))
        if aircraft == "c172x":  # its aileron actuators' dead band, compensated (c172x.aileron_command)
            self._tick_set = (_c172x_aileron_setter(self._tick_set[0], pm),) + self._tick_set[1:]
        self._state_get = tuple(r[k].get_double_value for k in _STATE_ORDER)
        # The trimmer's pitch trim: only the trim writes it (the built-in autopilot is off), so
        # it is read once here rather than every tick.
        self._pitch_trim_norm = r["pitch_trim"].get_double_value()
        self._run = self._fdm.run
        self._steps = 0
        self._t_target = 0.0
        self._targets = Targets(bank_rad=0.0, alt_m=initial.alt_m, tas_mps=initial.airspeed_mps)
        start = AutopilotState(
            # Start the integrators at the trimmer's surfaces: the c172x needs ~-0.18 aileron and
            # ~+0.06 rudder straight and level (prop torque, asymmetric aileron throws).
            LateralState(aileron_i=self._fdm["fcs/aileron-cmd-norm"], rudder_i=self._fdm["fcs/rudder-cmd-norm"]),
            LongitudinalState(
                pitch_trim_rad=self._fdm["attitude/theta-rad"], throttle_trim=self._fdm["fcs/throttle-cmd-norm"]
            ),
        )
        self._tick = FusedTick(
            start, self._targets, self._limits, gains, self._dt_control, backlash=aircraft == "c172x"
        )

    # -- set-up -------------------------------------------------------------------------------

    def _trim(self) -> None:
        i, f = self._initial, self._fdm
        f["ic/lat-geod-deg"] = i.lat_deg
        f["ic/long-gc-deg"] = i.lon_deg
        f["ic/h-sl-ft"] = i.alt_m / FT_M
        f["ic/terrain-elevation-ft"] = i.origin_alt_m / FT_M
        f["ic/psi-true-rad"] = i.yaw_rad
        wn, we = i.wind_ne_mps
        # JSBSim keeps the ground velocity when the IC wind changes, so give it the ground
        # velocity that makes the air-relative velocity the requested airspeed along the heading.
        f["ic/vw-mag-fps"] = math.hypot(wn, we) / FT_M
        f["ic/vw-dir-deg"] = math.degrees(math.atan2(we, wn))
        f["ic/vn-fps"] = (i.airspeed_mps * math.cos(i.yaw_rad) + wn) / FT_M
        f["ic/ve-fps"] = (i.airspeed_mps * math.sin(i.yaw_rad) + we) / FT_M
        f["ic/vd-fps"] = 0.0
        if not f.run_ic():
            raise SimulatorError("JSBSim backend: run_ic failed")
        f["propulsion/set-running"] = -1  # engines must be restarted after an IC or trim fails
        try:
            f["simulation/do_simple_trim"] = 1
        except jsbsim.TrimFailureError as e:
            raise SimulatorError(
                f"JSBSim backend: {self._aircraft} does not trim at {i.airspeed_mps:g} m/s, {i.alt_m:g} m: {e}"
            ) from e

    def _turbulence(self) -> None:
        """The scenario's turbulence, after the trim (a gusty trim does not converge): the
        stack's MIL-F-8785C Dryden gusts at the height above the origin, as JSBSim gusts
        (:mod:`sim_bridge.gusts` says why not JSBSim's own milspec model)."""
        i = self._initial
        self._gusts: ScenarioGusts | None = None
        if i.turbulence == "none":
            return
        self._gusts = ScenarioGusts(
            i.turbulence, i.alt_m - i.origin_alt_m, i.airspeed_mps, i.turbulence_seed, i.vehicle_id
        )
        pm = self._fdm.get_property_manager()
        self._gust_set = tuple(pm.get_node(name).set_double_value for name in _GUST_PROPS)
        self._gust_psi = pm.get_node("attitude/psi-rad").get_double_value
        self._apply_gusts(0.0)

    def _apply_gusts(self, dt_s: float) -> None:
        gusts = self._gusts
        assert gusts is not None
        gusts.advance(dt_s)
        for setter, value in zip(self._gust_set, gusts.ned(self._gust_psi()), strict=True):
            setter(value / FT_M)

    # -- PhysicsBackend -----------------------------------------------------------------------

    @property
    def time_s(self) -> float:
        return self._steps * self._dt_jsbsim

    def step(self, dt_s: float) -> None:
        """Advance simulated time by ``dt_s`` (rounded to whole JSBSim steps; the remainder
        carries over, so many small steps add up exactly). Not paced to the wall clock."""
        if not 0.0 <= dt_s < math.inf:  # NaN fails both comparisons
            raise SimulatorError(f"JSBSim backend: step dt_s must be finite and >= 0, got {dt_s!r}")
        self._t_target += dt_s
        end = round(self._t_target / self._dt_jsbsim)
        steps = self._steps
        if steps >= end:
            return
        run, k, control = self._run, self._steps_per_tick, self._control
        while steps < end:
            into_tick = steps % k
            if into_tick == 0:
                control()
            # The JSBSim steps up to the next control tick (or the end): nothing but run().
            n = min(end - steps, k - into_tick)
            for _ in repeat(None, n):
                run()
            steps += n
        self._steps = steps

    def _control(self) -> None:
        # One fused call (sim_bridge.tick) between the reads and the writes: the per-tick cost
        # beside ~50 µs of JSBSim steps is what decides the bridge's speed vs bare JSBSim.
        g_phi, g_theta, g_p, g_q, g_beta, g_psidot, g_vt, g_h, g_vd, g_elev = self._tick_get
        aileron, elevator, rudder, throttle = self._tick(
            g_phi(), g_theta(), g_p(), g_q(), g_beta(), g_psidot(),
            g_vt() * FT_M, g_h() * FT_M, -g_vd() * FT_M, self._pitch_trim_norm, g_elev(),
        )  # fmt: skip
        set_aileron, set_elevator, set_rudder, set_throttle = self._tick_set
        set_aileron(aileron)
        set_elevator(elevator)
        set_rudder(rudder)
        set_throttle(throttle)
        if self._gusts is not None:
            self._apply_gusts(self._dt_control)

    def state(self) -> BackendState:
        # Read only here, when asked (10 Hz in the endpoint), never per JSBSim step; getters
        # called one by one and the fields passed by position (a dict, a list comprehension or
        # keywords each cost more than the reads).
        g_phi, g_theta, g_psi, g_p, g_q, g_r, g_vt, g_vg, g_vn, g_ve, g_vd, g_h, g_lat, g_lon, g_thr = self._state_get
        vd = g_vd() * FT_M
        return BackendState(
            self._steps * self._dt_jsbsim,  # time_s
            g_lat(),
            g_lon(),
            g_h() * FT_M,  # alt_m
            g_phi(),  # roll
            g_theta(),  # pitch
            wrap_scalar(g_psi()),  # yaw
            g_p(),
            g_q(),
            g_r(),
            g_vt() * FT_M,  # airspeed (true)
            g_vg() * FT_M,  # groundspeed
            g_vn() * FT_M,
            g_ve() * FT_M,
            vd,
            -vd,  # climb
            100.0 * g_thr(),  # throttle_pct
        )

    def command_bank(self, roll_rad: float) -> None:
        """Hold this bank (rad, + right), clipped to the physical limits."""
        if not math.isfinite(roll_rad):
            raise SimulatorError(f"JSBSim backend: bank command must be finite, got {roll_rad!r}")
        self._set_targets(Targets(self._limits.clip(roll_rad), None, self._targets.alt_m, self._targets.tas_mps))

    def command_turn_rate(self, yaw_rate_radps: float) -> None:
        """Hold this coordinated heading rate (rad/s, + clockwise) within the bank limits."""
        if not math.isfinite(yaw_rate_radps):
            raise SimulatorError(f"JSBSim backend: turn-rate command must be finite, got {yaw_rate_radps!r}")
        self._set_targets(Targets(0.0, float(yaw_rate_radps), self._targets.alt_m, self._targets.tas_mps))

    def command_airspeed(self, airspeed_mps: float) -> None:
        """Hold this true airspeed, clipped to the airframe's range (c172x: :data:`C172X_TAS_RANGE_MPS`)."""
        if not math.isfinite(airspeed_mps):
            raise SimulatorError(f"JSBSim backend: airspeed command must be finite, got {airspeed_mps!r}")
        lo, hi = self._tas_range
        v = min(max(float(airspeed_mps), lo), hi)
        t = self._targets
        self._set_targets(Targets(t.bank_rad, t.yaw_rate_radps, t.alt_m, v))

    def command_altitude(self, alt_m: float) -> None:
        """Hold this absolute altitude (m)."""
        if not math.isfinite(alt_m):
            raise SimulatorError(f"JSBSim backend: altitude command must be finite, got {alt_m!r}")
        t = self._targets
        self._set_targets(Targets(t.bank_rad, t.yaw_rate_radps, float(alt_m), t.tas_mps))

    def physical_bank_limits(self) -> tuple[float, float]:
        return self._initial.bank_left_limit_rad, self._initial.bank_right_limit_rad

    def set_bank_limits(self, left_rad: float, right_rad: float) -> None:
        """Change the physical bank limits (both positive, rad); a held bank is re-clipped."""
        _check_limits(left_rad, right_rad)
        self._limits = BankLimits(float(left_rad), float(right_rad))
        self._tick.set_limits(self._limits)
        t = self._targets
        self._set_targets(Targets(self._limits.clip(t.bank_rad), t.yaw_rate_radps, t.alt_m, t.tas_mps))

    def _set_targets(self, targets: Targets) -> None:
        self._targets = targets
        self._tick.set_targets(targets)

    # -- extras (not in the protocol) ---------------------------------------------------------

    @property
    def bank_limits(self) -> BankLimits:
        return self._limits

    @property
    def fdm(self):
        """The underlying ``jsbsim.FGFDMExec`` (for tests and benchmarks; don't fly it by hand)."""
        return self._fdm
