"""The autopilot's own navigation, ArduPlane's way: wings level (MANUAL, FBWA), CIRCLE's gentle
bank, loiter about a centre (LOITER, RTL, AUTO without a mission) and GUIDED (the forced roll of
an external setpoint, a GUIDED_CHANGE_HEADING target, or the loiter about the GUIDED target).
Commands the backend only.

Runs every ``NAV_PERIOD_S`` simulated seconds. Loiter geometry and the turn-rate law are the
pure functions of :mod:`vehicles.loiter`; this module keeps the centre and picks the law.
"""

import math

from vehicles import loiter
from vehicles.backend import BackendState, PhysicsBackend
from vehicles.geodesy import LocalFrame
from vehicles.limits import G_MPS2, wrap_scalar

from . import modes
from .guided import GuidedState

NAV_PERIOD_S = 0.1  # loiter guidance rate (simulated seconds)
HEADING_GAIN = 1.0  # rad of bank per rad of heading error (ArduPlane's guidedHeading PID, P only)
PITCH_HOLD_S = 1.0  # a forced pitch climbs for this long ahead (the altitude target it sets)


class Navigator:
    def __init__(self, backend: PhysicsBackend, home: tuple[float, float, float], state: BackendState):
        self.backend = backend
        self.home = home
        self.centre = (state.lat_deg, state.lon_deg, state.alt_m)
        self.radius_m = 0.0  # 0: |WP_LOITER_RAD|
        self.ccw = False
        self.guided = GuidedState()
        self.next_s = 0.0
        self._frame: LocalFrame | None = None  # ENU about the centre, made when first needed
        self._alt_cmd: float | None = None

    def loiter_here(self, state: BackendState, sim_s: float, wp_loiter_rad: float) -> None:
        """LOITER: circle where the aircraft is now (mode_loiter.cpp ``_enter``), WP_LOITER_RAD's
        radius and direction."""
        self.centre = (state.lat_deg, state.lon_deg, state.alt_m)
        self.radius_m, self.ccw = 0.0, wp_loiter_rad < 0
        self.next_s = sim_s

    def loiter_home(self, state: BackendState, sim_s: float, radius_m: float = 0.0) -> None:
        """Circle home at the present altitude (RTL: mode_rtl.cpp; AUTO with no mission).
        ``radius_m`` (RTL_RADIUS) 0: WP_LOITER_RAD; negative: counter-clockwise."""
        self.centre = (self.home[0], self.home[1], state.alt_m)
        self.radius_m, self.ccw = abs(radius_m), radius_m < 0
        self.next_s = sim_s

    def command_altitude(self, alt_m: float) -> None:
        if alt_m != self._alt_cmd:
            self._alt_cmd = alt_m
            self.backend.command_altitude(alt_m)

    def step(self, mode: int, sim_s: float, read_state, params, limits_rad: tuple[float, float]) -> None:
        """Command the backend for ``mode`` if a navigation period has passed; ``read_state()``
        gives the backend's state (read only when needed); ``limits_rad`` the bank limits."""
        if sim_s < self.next_s:
            return
        self.next_s = sim_s + NAV_PERIOD_S
        if mode in (modes.MANUAL, modes.FBWA):
            self.backend.command_bank(0.0)
            return
        left, right = limits_rad
        if mode == modes.CIRCLE:
            # mode_circle.cpp ModeCircle::update: nav_roll_cd = roll_limit_cd / 3 (a right bank).
            self.backend.command_bank(math.radians(params["ROLL_LIMIT_DEG"]) / 3)
            return
        if mode == modes.GUIDED:
            self._guided(sim_s, read_state, params, left, right)
            return
        if mode in modes.SELF_LOITER_MODES:
            self._loiter(
                read_state(), self.centre, self.radius_m or abs(params["WP_LOITER_RAD"]), self.ccw, left, right
            )

    def _guided(self, sim_s: float, read_state, params, left: float, right: float) -> None:
        g = self.guided
        if g.pitch_forced(sim_s):
            lo, hi = math.radians(params["PTCH_LIM_MIN_DEG"]), math.radians(params["PTCH_LIM_MAX_DEG"])
            state = read_state()
            climb = state.airspeed_mps * math.sin(min(max(g.pitch_rad, lo), hi))
            self.command_altitude(state.alt_m + climb * PITCH_HOLD_S)
        else:
            self.command_altitude(g.alt_m)
        if g.roll_forced(sim_s):
            return  # the setpoint's bank was commanded when it came
        state = read_state()
        if g.heading_rad is not None:
            # mode_guided.cpp update(): the heading error through guidedHeading, the bank limited
            # to atan(accel/g) and the roll limit.
            error = wrap_scalar(g.heading_rad - state.yaw_rad)
            limit = min(math.atan(g.heading_accel_mps2 / G_MPS2), max(left, right))
            self.backend.command_bank(max(-limit, min(limit, HEADING_GAIN * error)))
            return
        centre = (g.lat_deg, g.lon_deg, g.alt_m)
        self._loiter(state, centre, g.loiter_radius(params["WP_LOITER_RAD"]), g.ccw, left, right)

    def _loiter(self, state: BackendState, centre, radius: float, ccw: bool, left: float, right: float) -> None:
        """Fly the circle about ``centre``: counter-clockwise is a left turn (positive turn rate)."""
        direction = 1 if ccw else -1
        radius = loiter.holdable_radius(max(radius, 1.0), state.airspeed_mps, left if ccw else right)
        if self._frame is None or (self._frame.lat_deg, self._frame.lon_deg) != centre[:2]:
            self._frame = LocalFrame(centre[0], centre[1], centre[2])
        east, north, _ = self._frame.to_enu(state.lat_deg, state.lon_deg, state.alt_m)
        course = math.atan2(state.vn_mps, state.ve_mps)
        u = float(loiter.loiter_turn_rate((east, north), course, state.groundspeed_mps, radius, direction))
        self.backend.command_turn_rate(-u)  # MAVLink yaw rate is + clockwise
