"""The command table: one handler per MAV_CMD, each returning its COMMAND_ACK result and any
message that follows the ACK (results as ArduPilot's ``GCS_MAVLINK`` / ``GCS_MAVLINK_Plane`` give them).

A handler gets the endpoint (``v``), the link the command came in on and a
:class:`VehicleCommand`; it checks every parameter it reads (NaN, Inf, out of range -> DENIED,
or FAILED where ArduPilot says so) before it changes anything.
"""

import math
from dataclasses import dataclass
from typing import NamedTuple

from vehicles.mavlink_profile import (
    MAV_CMD_GUIDED_CHANGE_ALTITUDE,
    MAV_CMD_GUIDED_CHANGE_HEADING,
    MAV_CMD_GUIDED_CHANGE_SPEED,
)
from vehicles.mavlink_profile import mavlink as M

from . import modes

ALT_FRAMES_RELATIVE = frozenset(
    {
        M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
        M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        M.MAV_FRAME_GLOBAL_TERRAIN_ALT,  # flat world: terrain is the home altitude
        M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
    }
)
ALT_FRAMES_ABSOLUTE = frozenset({M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT})


@dataclass(frozen=True)
class VehicleCommand:
    """COMMAND_LONG and COMMAND_INT in one shape (ArduPilot converts LONG to INT the same way)."""

    command: int
    params: tuple[float, float, float, float]
    x: float
    y: float
    z: float
    frame: int
    confirmation: int

    @classmethod
    def from_long(cls, msg) -> "VehicleCommand":
        """GCS_Common.cpp ``convert_COMMAND_LONG_to_COMMAND_INT``: the frame is relative altitude;
        a command that stores a location (``command_long_stores_location``: DO_REPOSITION) has
        its latitude and longitude scaled to degrees * 1e7 as COMMAND_INT carries them."""
        p = (msg.param1, msg.param2, msg.param3, msg.param4)
        x, y = msg.param5, msg.param6
        if msg.command in LOCATION_COMMANDS:
            x, y = _scaled_1e7(x), _scaled_1e7(y)
        return cls(msg.command, p, x, y, msg.param7, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, msg.confirmation)

    @classmethod
    def from_int(cls, msg) -> "VehicleCommand":
        return cls(msg.command, (msg.param1, msg.param2, msg.param3, msg.param4), msg.x, msg.y, msg.z, msg.frame, 0)


LOCATION_COMMANDS = frozenset({M.MAV_CMD_DO_REPOSITION})
LOCATION_ALT_MAX_M = 83000.0  # libraries/AP_Common/Location.h: |alt| beyond this is no location


def _scaled_1e7(degrees: float) -> float:
    return round(degrees * 1e7) if math.isfinite(degrees) else math.nan


class Reply(NamedTuple):
    result: int
    followup: object = None  # a message sent right after the ACK (e.g. the requested message)


DENIED = Reply(M.MAV_RESULT_DENIED)
FAILED = Reply(M.MAV_RESULT_FAILED)
ACCEPTED = Reply(M.MAV_RESULT_ACCEPTED)
UNSUPPORTED = Reply(M.MAV_RESULT_UNSUPPORTED)


def _msgid(value: float) -> int | None:
    """A message id from a float parameter, or None if it is not one."""
    if not math.isfinite(value) or value != int(value) or not 0 <= value < 2**24:
        return None
    return int(value)


def arm_disarm(v, link, cmd: VehicleCommand) -> Reply:
    result, armed = modes.arm_disarm_result(cmd.params[0], cmd.params[1], v.armed)
    if result == M.MAV_RESULT_FAILED:
        v.statustext(M.MAV_SEVERITY_WARNING, "Disarm refused: flying (force with 21196)")
    if armed is not None:
        v.set_armed(armed)
    return Reply(result)


def do_set_mode(v, link, cmd: VehicleCommand) -> Reply:
    result = modes.set_mode_result(cmd.params[0], cmd.params[1])
    if result == M.MAV_RESULT_ACCEPTED:
        v.enter_mode(int(cmd.params[1]))
    return Reply(result)


def set_message_interval(v, link, cmd: VehicleCommand) -> Reply:
    msgid, interval_us = _msgid(cmd.params[0]), cmd.params[1]
    if msgid is None or not math.isfinite(interval_us):
        return DENIED
    if msgid not in v.stream_hz:
        return FAILED
    if interval_us == 0:
        interval = 1.0 / v.stream_hz[msgid]
    elif interval_us == -1:
        interval = 0.0
    elif interval_us < 0:
        return FAILED
    else:
        interval = interval_us * 1e-6  # capped to the 50 Hz ... 1/60 Hz window by the scheduler
    v.set_stream_interval(link, msgid, interval)
    return ACCEPTED


def get_message_interval(v, link, cmd: VehicleCommand) -> Reply:
    msgid = _msgid(cmd.params[0])
    if msgid is None:
        return DENIED
    if msgid not in v.stream_hz:
        return FAILED
    interval = link.streams.interval_s(msgid)
    return Reply(
        M.MAV_RESULT_ACCEPTED, M.MAVLink_message_interval_message(msgid, int(interval * 1e6) if interval > 0 else -1)
    )


def request_message(v, link, cmd: VehicleCommand) -> Reply:
    msgid = _msgid(cmd.params[0])
    if msgid is None:
        return DENIED
    try:
        return Reply(M.MAV_RESULT_ACCEPTED, v.encode(msgid))
    except KeyError:
        return FAILED


def request_autopilot_capabilities(v, link, cmd: VehicleCommand) -> Reply:
    return Reply(M.MAV_RESULT_ACCEPTED, v.encode(M.MAVLINK_MSG_ID_AUTOPILOT_VERSION))


def _speed_ok(v, speed: float) -> bool:
    return math.isfinite(speed) and v.params["AIRSPEED_MIN"] <= speed <= v.params["AIRSPEED_MAX"]


def guided_change_speed(v, link, cmd: VehicleCommand) -> Reply:
    """GCS_MAVLink_Plane.cpp guided slew commands: only in GUIDED (FAILED), airspeed type only
    (DENIED), within AIRSPEED_MIN..MAX (``ModeGuided::handle_change_airspeed``, else FAILED)."""
    if v.mode != modes.GUIDED:
        return FAILED
    if cmd.params[0] != M.SPEED_TYPE_AIRSPEED:
        return DENIED
    if not _speed_ok(v, cmd.params[1]):
        return FAILED  # ArduPlane: handle_change_airspeed() refused it
    v.backend.command_airspeed(cmd.params[1])
    return ACCEPTED


def do_change_speed(v, link, cmd: VehicleCommand) -> Reply:
    if v.mode not in (modes.GUIDED, modes.AUTO):
        return FAILED
    if cmd.params[0] not in (M.SPEED_TYPE_AIRSPEED, M.SPEED_TYPE_GROUNDSPEED) or not _speed_ok(v, cmd.params[1]):
        return FAILED
    v.backend.command_airspeed(cmd.params[1])
    return ACCEPTED


def _altitude_abs(v, frame: int, z: float) -> float | None:
    """Absolute altitude of ``z`` in ``frame`` (``mavlink_coordinate_frame_to_location_alt_frame``:
    global, relative, terrain = relative on our flat world), or None for another frame."""
    if frame in ALT_FRAMES_RELATIVE:
        return v.home[2] + z
    if frame in ALT_FRAMES_ABSOLUTE:
        return z
    return None


def guided_change_altitude(v, link, cmd: VehicleCommand) -> Reply:
    """GCS_MAVLink_Plane.cpp ``handle_command_int_guided_slew_commands``: only in GUIDED (FAILED),
    z of 0 or -1 DENIED, a frame without an altitude DENIED; the GUIDED altitude target moves."""
    if v.mode != modes.GUIDED:
        return FAILED
    if cmd.z in (-1.0, 0.0) or not math.isfinite(cmd.z):
        return DENIED
    alt = _altitude_abs(v, cmd.frame, cmd.z)
    if alt is None or not v.relative_altitude_ok(alt - v.home[2]):
        return DENIED  # underground, above 10 km, or outside the fence's altitudes (ours)
    v.guided.alt_m = alt
    return ACCEPTED


def guided_change_heading(v, link, cmd: VehicleCommand) -> Reply:
    """43002, same handler: only in GUIDED (FAILED); heading outside [0, 360) or a type other
    than course-over-ground (0) or heading (1) DENIED. The heading is held while no roll is forced."""
    if v.mode != modes.GUIDED:
        return FAILED
    kind, heading = cmd.params[0], cmd.params[1]
    if not 0.0 <= heading < 360.0 or int(kind) not in (M.HEADING_TYPE_COURSE_OVER_GROUND, M.HEADING_TYPE_HEADING):
        return DENIED
    v.guided.heading_rad = math.radians(heading if heading <= 180.0 else heading - 360.0)
    v.guided.heading_accel_mps2 = max(cmd.params[2], 0.05)
    return ACCEPTED


def do_reposition(v, link, cmd: VehicleCommand) -> Reply:
    """GCS_MAVLink_Plane.cpp ``handle_command_int_do_reposition``: a valid location (else DENIED)
    inside the fence (AC_Fence ``check_destination_within_fence``, else DENIED) becomes the
    GUIDED target, in GUIDED or with MAV_DO_REPOSITION_FLAGS_CHANGE_MODE in param2 (else
    FAILED); param4 non-zero: counter-clockwise; param3 > 0: the loiter radius
    (``ModeGuided::set_radius_and_direction``)."""
    lat, lon = cmd.x * 1e-7, cmd.y * 1e-7
    if not (math.isfinite(lat) and math.isfinite(lon) and abs(lat) <= 90.0 and abs(lon) <= 180.0):
        return DENIED  # check_latlng
    if (lat, lon) == (0.0, 0.0) or not math.isfinite(cmd.z) or abs(cmd.z) > LOCATION_ALT_MAX_M:
        return DENIED  # Location::sanitize replaced it: "don't load it"
    alt = _altitude_abs(v, cmd.frame, cmd.z)
    if alt is None:
        return DENIED
    ccw = not (math.isnan(cmd.params[3]) or cmd.params[3] == 0.0)
    if not v.destination_in_fence(lat, lon, alt):
        return DENIED
    change_mode = math.isfinite(cmd.params[1]) and int(cmd.params[1]) & M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE
    if not change_mode and v.mode != modes.GUIDED:
        return FAILED
    v.enter_mode(modes.GUIDED)
    v.guided.heading_rad = None
    v.guided.set_wp(lat, lon, alt, ccw, v.params["WP_LOITER_RAD"])
    radius = cmd.params[2]
    if not math.isnan(radius) and radius > 0:
        v.guided.set_radius_and_direction(radius, ccw)
    return ACCEPTED


def loiter_unlim(v, link, cmd: VehicleCommand) -> Reply:
    v.enter_mode(modes.LOITER)
    return ACCEPTED


def return_to_launch(v, link, cmd: VehicleCommand) -> Reply:
    v.enter_mode(modes.RTL)
    return ACCEPTED


# command -> (handler, indices of param1..4 it reads). A NaN or Inf in a parameter a command
# reads is DENIED before the handler runs (ArduPilot: MAV_RESULT_DENIED for invalid parameters).
COMMANDS = {
    M.MAV_CMD_COMPONENT_ARM_DISARM: (arm_disarm, (0, 1)),
    M.MAV_CMD_DO_SET_MODE: (do_set_mode, (0, 1)),
    M.MAV_CMD_SET_MESSAGE_INTERVAL: (set_message_interval, (0, 1)),
    M.MAV_CMD_GET_MESSAGE_INTERVAL: (get_message_interval, (0,)),
    M.MAV_CMD_REQUEST_MESSAGE: (request_message, (0,)),
    M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: (request_autopilot_capabilities, ()),
    MAV_CMD_GUIDED_CHANGE_SPEED: (guided_change_speed, (0, 1)),
    MAV_CMD_GUIDED_CHANGE_ALTITUDE: (guided_change_altitude, ()),  # reads z: checked in the handler
    MAV_CMD_GUIDED_CHANGE_HEADING: (guided_change_heading, (0, 1, 2)),
    M.MAV_CMD_DO_REPOSITION: (do_reposition, ()),  # NaN param3/param4 mean "unchanged"/CW there
    M.MAV_CMD_DO_CHANGE_SPEED: (do_change_speed, (0, 1)),
    M.MAV_CMD_NAV_LOITER_UNLIM: (loiter_unlim, ()),
    M.MAV_CMD_NAV_RETURN_TO_LAUNCH: (return_to_launch, ()),
}


def run(v, link, cmd: VehicleCommand) -> Reply:
    """The reply to ``cmd``: UNSUPPORTED for a command not in the table, DENIED for a non-finite
    parameter it reads."""
    entry = COMMANDS.get(cmd.command)
    if entry is None:
        return UNSUPPORTED
    handler, reads = entry
    if not all(math.isfinite(cmd.params[i]) for i in reads):
        return DENIED
    return handler(v, link, cmd)
