"""Pure telemetry encoders: the vehicle's state in, one MAVLink message out (no sockets, no clock).

Each encoder takes a :class:`Snapshot` (what the autopilot knows at one instant) and returns a
pymavlink message object; :func:`encode` picks one by message id and raises ``KeyError`` for a
message this vehicle does not produce (REQUEST_MESSAGE answers FAILED then, as ArduPilot does).
"""

import math
from dataclasses import dataclass

from vehicles.backend import BackendState
from vehicles.mavlink_profile import mavlink as M

FIRMWARE_VERSION = (4 << 24) | (6 << 16) | (0 << 8) | 255  # reported as "4.6.0 official"
# The sensors and control loops this vehicle really has: present, enabled and healthy. Also the
# pre-arm checks (GCS_Common.cpp update_sensor_status_flags: present, enabled when any arming
# check is, healthy when armed or passing: ours always pass; MAVSDK reads it as "armable").
SENSORS = (
    M.MAV_SYS_STATUS_PREARM_CHECK
    | M.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | M.MAV_SYS_STATUS_SENSOR_3D_MAG
    | M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | M.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE
    | M.MAV_SYS_STATUS_SENSOR_GPS
    | M.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
    | M.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | M.MAV_SYS_STATUS_SENSOR_YAW_POSITION
    | M.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | M.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    | M.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | M.MAV_SYS_STATUS_AHRS
)
CAPABILITIES = (
    M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | M.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
    | M.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
    | M.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | M.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
)


@dataclass(frozen=True)
class FenceView:
    """What SYS_STATUS and FENCE_STATUS say about the geofence (all False/0: no fence)."""

    present: bool = False  # FENCE_TYPE names a limit (AC_Fence::present)
    enabled: bool = False
    breached: bool = False
    breach_count: int = 0
    breach_type: int = 0  # FENCE_BREACH
    breach_time_ms: int = 0


NO_FENCE = FenceView()


@dataclass(frozen=True)
class Snapshot:
    """The autopilot at one instant: physics state plus what the endpoint adds to it."""

    state: BackendState
    sim_s: float
    armed: bool
    home: tuple[float, float, float]  # lat_deg, lon_deg, alt_m
    system_id: int
    boot_unix_s: float
    fence: FenceView = NO_FENCE

    @property
    def boot_ms(self) -> int:
        return int(self.sim_s * 1000.0) & 0xFFFFFFFF


def _i16(value: float) -> int:
    return int(max(-32768, min(32767, round(value))))


def _heading_cdeg(s: BackendState) -> int:
    return int(round(math.degrees(s.yaw_rad) * 100.0)) % 36000


def global_position_int(snap: Snapshot):
    s = snap.state
    return M.MAVLink_global_position_int_message(
        snap.boot_ms,
        int(round(s.lat_deg * 1e7)),
        int(round(s.lon_deg * 1e7)),
        int(round(s.alt_m * 1000.0)),
        int(round((s.alt_m - snap.home[2]) * 1000.0)),
        _i16(s.vn_mps * 100.0),
        _i16(s.ve_mps * 100.0),
        _i16(s.vd_mps * 100.0),
        _heading_cdeg(s),
    )


def attitude(snap: Snapshot):
    s = snap.state
    return M.MAVLink_attitude_message(
        snap.boot_ms, s.roll_rad, s.pitch_rad, s.yaw_rad, s.rollspeed_radps, s.pitchspeed_radps, s.yawspeed_radps
    )


def vfr_hud(snap: Snapshot):
    s = snap.state
    throttle = int(max(0.0, min(100.0, s.throttle_pct))) if snap.armed else 0
    return M.MAVLink_vfr_hud_message(
        s.airspeed_mps, s.groundspeed_mps, _heading_cdeg(s) // 100, throttle, s.alt_m, s.climb_mps
    )


def sys_status(snap: Snapshot):
    """Present/enabled/health bits that tell the truth, as ArduPilot sets the geofence's
    (GCS_Common.cpp ``update_sensor_status_flags`` with libraries/AC_Fence/AC_Fence.cpp
    ``sys_status_present/enabled/failed``): present when FENCE_TYPE names a limit, enabled when
    it is on and its action is not report-only, and healthy whenever no fence is breached, so
    with or without a fence. A ground station reads a clear health bit as "fence breach"."""
    present, enabled, health = SENSORS, SENSORS, SENSORS | M.MAV_SYS_STATUS_GEOFENCE
    if snap.fence.present:
        present |= M.MAV_SYS_STATUS_GEOFENCE
        if snap.fence.enabled:
            enabled |= M.MAV_SYS_STATUS_GEOFENCE
        if snap.fence.breached:
            health &= ~M.MAV_SYS_STATUS_GEOFENCE
    return M.MAVLink_sys_status_message(present, enabled, health, 100, 12600, -1, 100, 0, 0, 0, 0, 0, 0)


def system_time(snap: Snapshot):
    return M.MAVLink_system_time_message(int((snap.boot_unix_s + snap.sim_s) * 1e6), snap.boot_ms)


def gps_raw_int(snap: Snapshot):
    s = snap.state
    course = math.degrees(math.atan2(s.ve_mps, s.vn_mps)) % 360.0
    return M.MAVLink_gps_raw_int_message(
        int(snap.sim_s * 1e6),
        M.GPS_FIX_TYPE_3D_FIX,
        int(round(s.lat_deg * 1e7)),
        int(round(s.lon_deg * 1e7)),
        int(round(s.alt_m * 1000.0)),
        80,
        120,
        int(round(s.groundspeed_mps * 100.0)),
        int(round(course * 100.0)) % 36000,
        14,
    )


def home_position(snap: Snapshot):
    lat, lon, alt = snap.home
    return M.MAVLink_home_position_message(
        int(round(lat * 1e7)), int(round(lon * 1e7)), int(round(alt * 1000.0)), 0, 0, 0, [1, 0, 0, 0], 0, 0, 0,
        int(snap.sim_s * 1e6),
    )  # fmt: skip


def autopilot_version(snap: Snapshot):
    return M.MAVLink_autopilot_version_message(
        CAPABILITIES, FIRMWARE_VERSION, 0, 0, 0, b"circumnv", b"\0" * 8, b"\0" * 8, 0, 0, snap.system_id
    )


def fence_status(snap: Snapshot):
    f = snap.fence
    return M.MAVLink_fence_status_message(
        int(f.breached), f.breach_count & 0xFFFF, f.breach_type, f.breach_time_ms & 0xFFFFFFFF
    )


def wind_ne_mps(s: BackendState) -> tuple[float, float]:
    """The wind (north, east, m/s, where it blows TO) an autopilot estimates from its wind
    triangle: ground velocity minus the true airspeed along the heading (sideslip neglected).
    This is ArduPilot DCM's straight-flight form (AP_AHRS_DCM::estimate_wind) without its ~1 s
    low-pass; EKF3's and PX4's EKF2 wind states are smoother, so gusts show here sooner."""
    return s.vn_mps - s.airspeed_mps * math.cos(s.yaw_rad), s.ve_mps - s.airspeed_mps * math.sin(s.yaw_rad)


def wind(snap: Snapshot):
    """WIND (168) as GCS_MAVLINK_Plane::send_wind forms it from ``AP::ahrs().wind_estimate()``:
    ``direction = degrees(atan2f(-wind.y, -wind.x))``, where it blows FROM, in -180..180 (not
    wrapped: 306.9 deg goes out as -53.1), ``speed = wind.length()``, ``speed_z = wind.z`` (NED,
    + down; no vertical wind is modelled, so 0)."""
    wind_n, wind_e = wind_ne_mps(snap.state)
    direction = math.degrees(math.atan2(-wind_e, -wind_n))
    return M.MAVLink_wind_message(direction, math.hypot(wind_n, wind_e), 0.0)


ENCODERS = {
    M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: global_position_int,
    M.MAVLINK_MSG_ID_ATTITUDE: attitude,
    M.MAVLINK_MSG_ID_VFR_HUD: vfr_hud,
    M.MAVLINK_MSG_ID_SYS_STATUS: sys_status,
    M.MAVLINK_MSG_ID_SYSTEM_TIME: system_time,
    M.MAVLINK_MSG_ID_GPS_RAW_INT: gps_raw_int,
    M.MAVLINK_MSG_ID_HOME_POSITION: home_position,
    M.MAVLINK_MSG_ID_AUTOPILOT_VERSION: autopilot_version,
    M.MAVLINK_MSG_ID_FENCE_STATUS: fence_status,
    M.MAVLINK_MSG_ID_WIND: wind,
}


def encode(msgid: int, snap: Snapshot):
    """The message ``msgid`` for ``snap``; ``KeyError`` if this vehicle has no such message."""
    return ENCODERS[msgid](snap)


def heartbeat(mode: int, armed: bool, base_mode: int, failsafe: bool = False):
    """system_status as GCS_MAVLink_Plane.cpp ``vehicle_system_status``: CRITICAL while a
    failsafe is on, ACTIVE flying (armed), STANDBY otherwise."""
    status = M.MAV_STATE_CRITICAL if failsafe else M.MAV_STATE_ACTIVE if armed else M.MAV_STATE_STANDBY
    return M.MAVLink_heartbeat_message(M.MAV_TYPE_FIXED_WING, M.MAV_AUTOPILOT_ARDUPILOTMEGA, base_mode, mode, status, 3)


def statustext(severity: int, text: str):
    return M.MAVLink_statustext_message(severity, text[:50].encode(), 0, 0)
