"""ArduPlane's GUIDED state, pure: the GUIDED target, its loiter radius and direction, the
forced attitude of external setpoints and the guided slews (43000-43002).

Sources (ArduPlane 4.6):
- ``ModeGuided::_enter`` (mode_guided.cpp): the target is where the aircraft is when GUIDED is
  entered, and the radius is reset to WP_LOITER_RAD (``active_radius_m = 0``).
- ``Plane::set_guided_WP`` (commands.cpp): the loiter turns counter-clockwise when the location
  says so or WP_LOITER_RAD is negative, clockwise otherwise.
- ``ModeGuided::set_radius_and_direction`` (mode_guided.cpp): a DO_REPOSITION with param3 > 0
  sets the radius (|param3|, at most 65535) and the direction.
- ``ModeGuided::update`` (mode_guided.cpp): a roll forced by SET_ATTITUDE_TARGET in the last 3 s
  is flown (clamped to the roll limit); otherwise the aircraft navigates to the target and
  loiters there (``calc_nav_roll`` / ``navigate`` -> ``update_loiter``). Pitch the same way,
  clamped to PTCH_LIM_MIN/MAX_DEG; otherwise TECS holds the target's altitude.
"""

from dataclasses import dataclass

from vehicles.mavlink_profile import SETPOINT_TIMEOUT_S

RADIUS_MAX_M = 65535.0  # set_radius_and_direction constrains to uint16


@dataclass
class GuidedState:
    lat_deg: float = 0.0
    lon_deg: float = 0.0
    alt_m: float = 0.0  # absolute altitude the target is held at
    radius_m: float = 0.0  # 0: |WP_LOITER_RAD|
    ccw: bool = False
    roll_rad: float = 0.0  # the last forced roll and pitch, and when they came (simulated s)
    roll_at_s: float = -1e18
    pitch_rad: float = 0.0
    pitch_at_s: float = -1e18
    heading_rad: float | None = None  # GUIDED_CHANGE_HEADING target (clockwise from north), or None
    heading_accel_mps2: float = 0.05

    def enter(self, lat_deg: float, lon_deg: float, alt_m: float, wp_loiter_rad: float) -> None:
        """Entering GUIDED from another mode (ModeGuided::_enter)."""
        self.radius_m = 0.0
        self.heading_rad = None
        self.roll_at_s = self.pitch_at_s = -1e18
        self.set_wp(lat_deg, lon_deg, alt_m, False, wp_loiter_rad)

    def set_wp(self, lat_deg: float, lon_deg: float, alt_m: float, loc_ccw: bool, wp_loiter_rad: float) -> None:
        """Plane::set_guided_WP: a new target; the direction from the location or WP_LOITER_RAD's sign."""
        self.lat_deg, self.lon_deg, self.alt_m = float(lat_deg), float(lon_deg), float(alt_m)
        self.ccw = bool(loc_ccw) or wp_loiter_rad < 0

    def set_radius_and_direction(self, radius_m: float, ccw: bool) -> None:
        self.radius_m = min(abs(float(radius_m)), RADIUS_MAX_M)
        self.ccw = bool(ccw)

    def loiter_radius(self, wp_loiter_rad: float) -> float:
        return self.radius_m if self.radius_m > 0 else max(abs(wp_loiter_rad), 1.0)

    def force_roll(self, roll_rad: float, now_s: float) -> None:
        self.roll_rad, self.roll_at_s = float(roll_rad), now_s

    def force_pitch(self, pitch_rad: float, now_s: float) -> None:
        self.pitch_rad, self.pitch_at_s = float(pitch_rad), now_s

    def roll_forced(self, now_s: float) -> bool:
        """True while a forced roll is less than 3 s old (ArduPlane's fixed timeout)."""
        return now_s - self.roll_at_s < SETPOINT_TIMEOUT_S

    def pitch_forced(self, now_s: float) -> bool:
        return now_s - self.pitch_at_s < SETPOINT_TIMEOUT_S
