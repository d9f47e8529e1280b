"""Per-autopilot profiles behind the ``VehicleLink`` seam, picked from HEARTBEAT.autopilot.

A profile says what differs between autopilots for the agent: the mode it steers in and the
names of the modes, how modes are switched, the setpoint it sends, how speed and height are
held, and the start sequence. ``MavlinkVehicleLink`` asks :func:`profile_for` on connect and
delegates to the profile; nothing above the link (runner, start-up) asks which autopilot it is.

- ArduPilot (MAV_AUTOPILOT 3, and any other not known): GUIDED, the roll-only setpoint, 43000 /
  43001 (:mod:`mission.link.guided`; docs/reference/arduplane.md);
- PX4 (MAV_AUTOPILOT 12): OFFBOARD, attitude + thrust with the agent's own speed and height
  hold (:mod:`mission.link.px4`; docs/reference/px4.md).
"""

from __future__ import annotations

from mission.link.guided import prepare_guided
from mission.link.px4 import Px4Profile
from mission.link.steering import Steering
from vehicles.mavlink_profile import MODE_NAMES, mavlink


class ArduPlaneProfile:
    name = "arduplane"
    steer_mode = "GUIDED"
    mode_names = MODE_NAMES

    def __init__(self, full_attitude: bool = False):
        self.full_attitude = full_attitude

    def steering(self, link) -> Steering:
        return Steering(link, link.telemetry, self.full_attitude)

    def set_mode(self, link, mode, timeout_s: float = 3.0) -> None:
        link.commands.set_mode(mode, timeout_s)

    def set_airspeed(self, link, speed_mps: float, timeout_s: float = 3.0) -> None:
        link.commands.set_airspeed(speed_mps, timeout_s)

    def set_altitude(self, link, altitude_m: float, timeout_s: float = 3.0) -> None:
        link.commands.set_altitude(altitude_m, timeout_s)

    # A long safe hold hands over by stopping the setpoints: 3 s later ArduPlane's GUIDED timeout
    # flies the GUIDED target the agent set at start (mode_guided.cpp); the mode stays GUIDED, so
    # taking back is just steering again.
    hand_over_mode = None

    def hand_over(self, link, east_m, north_m, altitude_m, radius_m, ccw, timeout_s=3.0) -> None:
        return None

    def take_back(self, link, timeout_s=3.0) -> None:
        return None

    def keep_alive(self, link, bank_rad: float, now_s: float) -> None:
        """Nothing: out of GUIDED no setpoint goes out (the pilot wins), and ArduPlane needs none
        to enter GUIDED."""

    def take_control(self, link, speed_mps, altitude_m, timeout_s=3.0, *, stream_rates_hz=None, before_arm=None):
        return prepare_guided(
            link, speed_mps, altitude_m, timeout_s, stream_rates_hz=stream_rates_hz, before_arm=before_arm
        )


def profile_for(autopilot: int, full_attitude: bool = False):
    """The profile of a HEARTBEAT.autopilot (MAV_AUTOPILOT): PX4's for 12, ArduPlane's otherwise."""
    if autopilot == mavlink.MAV_AUTOPILOT_PX4:
        return Px4Profile()
    return ArduPlaneProfile(full_attitude)
