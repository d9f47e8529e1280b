"""The ArduPlane-flavoured MAVLink profile of docs/reference/mavlink.md, defined once for both ends.

Numbers come from ArduPilot itself (ArduPlane ``Mode::Number``, ``GCS_MAVLINK`` command
handlers) so that a real ArduPlane can stand in for our vehicles. The pymavlink dialect is
imported here and nowhere else in the pure-maths packages.
"""

from pymavlink.dialects.v20 import ardupilotmega as mavlink  # MAVLink 2 codec + all enums

# ArduPlane custom_mode numbers (ArduPlane/mode.h). Only those our vehicles implement.
MODES: dict[str, int] = {
    "MANUAL": 0,
    "CIRCLE": 1,
    "FBWA": 5,
    "AUTO": 10,
    "RTL": 11,
    "LOITER": 12,
    "GUIDED": 15,
}
MODE_NAMES: dict[int, str] = {number: name for name, number in MODES.items()}

# Component id of the autopilot; companion computers share the sysid with another compid.
AUTOPILOT_COMPONENT = mavlink.MAV_COMP_ID_AUTOPILOT1
COMPANION_COMPONENT = mavlink.MAV_COMP_ID_ONBOARD_COMPUTER

# ArduPilot's "force" magic numbers for ARM_DISARM param2 (AP_Arming).
FORCE_ARM_MAGIC = 2989.0
FORCE_DISARM_MAGIC = 21196.0

# ArduPilot-specific guided slew commands (ardupilotmega.xml).
MAV_CMD_GUIDED_CHANGE_SPEED = 43000
MAV_CMD_GUIDED_CHANGE_ALTITUDE = 43001
MAV_CMD_GUIDED_CHANGE_HEADING = 43002

# ArduPlane's external-attitude timeout (mode_guided.cpp ModeGuided::update, fixed 3000 ms): no
# forced roll for this long -> back to the GUIDED target, loitering there.
SETPOINT_TIMEOUT_S = 3.0

# A link is lost after this long (wall clock) without a HEARTBEAT.
HEARTBEAT_TIMEOUT_S = 3.0

# The telemetry messages a vehicle streams by default and their rates (Hz).
# ATTITUDE goes first so a receiver that builds its state on GLOBAL_POSITION_INT has the
# attitude of the same instant.
DEFAULT_STREAM_HZ: dict[int, float] = {
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 10.0,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 10.0,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: 10.0,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 10.0,
    mavlink.MAVLINK_MSG_ID_SYSTEM_TIME: 1.0,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: 1.0,
    # ArduPlane's own wind estimate, in SRn_EXTRA3 at its 1 Hz default (GCS_MAVLink_Parameters.cpp
    # AP_MAV_DEFAULT_STREAM_RATE_EXTRA3 for ArduPlane; STREAM_EXTRA3_msgs has MSG_WIND).
    mavlink.MAVLINK_MSG_ID_WIND: 1.0,
}

# REQUEST_DATA_STREAM groups (MAV_DATA_STREAM) -> messages, and the SRn_ parameter of each,
# following ArduPilot's stream groups where our messages live.
DATA_STREAMS: dict[int, tuple[str, tuple[int, ...]]] = {
    mavlink.MAV_DATA_STREAM_EXTENDED_STATUS: (
        "EXT_STAT",
        (mavlink.MAVLINK_MSG_ID_SYS_STATUS, mavlink.MAVLINK_MSG_ID_GPS_RAW_INT),
    ),
    mavlink.MAV_DATA_STREAM_POSITION: ("POSITION", (mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,)),
    mavlink.MAV_DATA_STREAM_EXTRA1: ("EXTRA1", (mavlink.MAVLINK_MSG_ID_ATTITUDE,)),
    mavlink.MAV_DATA_STREAM_EXTRA2: ("EXTRA2", (mavlink.MAVLINK_MSG_ID_VFR_HUD,)),
    mavlink.MAV_DATA_STREAM_EXTRA3: ("EXTRA3", (mavlink.MAVLINK_MSG_ID_SYSTEM_TIME, mavlink.MAVLINK_MSG_ID_WIND)),
}

# What goes both ways at the control rate (the streams, the setpoints, the heartbeats and the
# fence status that rides with them): encoded and decoded on vehicles.mavlink_fastpath.
FAST_PATH_MESSAGES = (
    "HEARTBEAT", "ATTITUDE", "GLOBAL_POSITION_INT", "VFR_HUD", "SYS_STATUS", "SYSTEM_TIME", "GPS_RAW_INT",
    "FENCE_STATUS", "SET_ATTITUDE_TARGET",
)  # fmt: skip

# SET_ATTITUDE_TARGET type_mask bits ("ignore" flags).
ATT_IGNORE_ROLL_RATE = mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
ATT_IGNORE_PITCH_RATE = mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
ATT_IGNORE_YAW_RATE = mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE
ATT_IGNORE_THROTTLE = mavlink.ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE
ATT_IGNORE_ATTITUDE = mavlink.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE

# Bank setpoint, ArduPlane form: ArduPlane reads the roll from q whenever the roll-rate bit is
# clear, and forces pitch and yaw too when the attitude bit is clear (which would override its
# altitude hold). So "roll only" = attitude, pitch-rate, yaw-rate and throttle ignored.
BANK_SETPOINT_MASK = ATT_IGNORE_ATTITUDE | ATT_IGNORE_PITCH_RATE | ATT_IGNORE_YAW_RATE | ATT_IGNORE_THROTTLE
# Bank setpoint, full-attitude form (PX4 fixed-wing offboard): q used, rates and throttle ignored.
FULL_ATTITUDE_MASK = ATT_IGNORE_ROLL_RATE | ATT_IGNORE_PITCH_RATE | ATT_IGNORE_YAW_RATE | ATT_IGNORE_THROTTLE
# Turn-rate setpoint: attitude ignored, body yaw rate carries the turn rate (+ clockwise).
TURN_RATE_SETPOINT_MASK = ATT_IGNORE_ATTITUDE | ATT_IGNORE_ROLL_RATE | ATT_IGNORE_PITCH_RATE | ATT_IGNORE_THROTTLE

RESULT_NAMES: dict[int, str] = {
    mavlink.MAV_RESULT_ACCEPTED: "ACCEPTED",
    mavlink.MAV_RESULT_TEMPORARILY_REJECTED: "TEMPORARILY_REJECTED",
    mavlink.MAV_RESULT_DENIED: "DENIED",
    mavlink.MAV_RESULT_UNSUPPORTED: "UNSUPPORTED",
    mavlink.MAV_RESULT_FAILED: "FAILED",
    mavlink.MAV_RESULT_IN_PROGRESS: "IN_PROGRESS",
}
