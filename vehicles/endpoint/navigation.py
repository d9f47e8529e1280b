"""The autopilot's own navigation: wings level, CIRCLE, and loiter about a centre (LOITER, RTL,
AUTO without a mission, and GUIDED after the setpoint timeout). Commands the backend only.

Runs every ``NAV_PERIOD_S`` simulated seconds. Loiter geometry and the turn-rate law are the
pure functions of :mod:`vehicles.loiter`; this module keeps the centre and picks the law.
"""

import math

from vehicles import loiter
from vehicles.backend import BackendState, PhysicsBackend
from vehicles.geodesy import LocalFrame

from . import modes

NAV_PERIOD_S = 0.1  # loiter guidance rate (simulated seconds)


class Navigator:
    def __init__(self, backend: PhysicsBackend, home: tuple[float, float, float], state: BackendState):
        self.backend = backend
        self.home = home
        self.centre = (state.lat_deg, state.lon_deg, state.alt_m)
        self.radius_m: float | None = None  # None: WP_LOITER_RAD
        self.next_s = 0.0
        self._frame: LocalFrame | None = None  # ENU about the centre, made when first needed

    def loiter_here(self, state: BackendState, sim_s: float) -> None:
        """Circle where the aircraft is now (LOITER, GUIDED timeout)."""
        self.centre = (state.lat_deg, state.lon_deg, state.alt_m)
        self.radius_m = None
        self.next_s = sim_s

    def loiter_home(self, state: BackendState, sim_s: float, radius_m: float | None = None) -> None:
        """Circle home at the present altitude (RTL, AUTO with no mission)."""
        self.centre = (self.home[0], self.home[1], state.alt_m)
        self.radius_m = radius_m
        self.next_s = sim_s

    def step(self, mode: int, loitering: bool, sim_s: float, read_state, params) -> None:
        """Command the backend for ``mode`` if a navigation period has passed; ``read_state()``
        gives the backend's state (read only when a loiter needs it)."""
        if sim_s < self.next_s:
            return
        self.next_s = sim_s + NAV_PERIOD_S
        if mode in (modes.MANUAL, modes.FBWA):
            self.backend.command_bank(0.0)
            return
        left = math.radians(params["ROLL_LIM_LFT_DEG"])
        right = math.radians(params["ROLL_LIM_RGT_DEG"])
        if mode == modes.CIRCLE:
            # ArduPlane CIRCLE: a gentle constant-bank turn; we turn toward the stronger side.
            self.backend.command_bank(-left / 3 if left >= right else right / 3)
            return
        if not loitering:
            return
        state = read_state()
        radius = self.radius_m if self.radius_m is not None else params["WP_LOITER_RAD"]
        direction, radius = loiter.loiter_plan(radius, state.airspeed_mps, left, right)
        if self._frame is None or (self._frame.lat_deg, self._frame.lon_deg, self._frame.alt_m) != self.centre:
            self._frame = LocalFrame(*self.centre)
        east, north, _ = self._frame.to_enu(state.lat_deg, state.lon_deg, state.alt_m)
        course = math.atan2(state.vn_mps, state.ve_mps)
        u = float(loiter.loiter_turn_rate((east, north), course, state.groundspeed_mps, radius, direction))
        self.backend.command_turn_rate(-u)  # MAVLink yaw rate is + clockwise
