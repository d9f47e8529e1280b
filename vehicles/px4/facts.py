"""PX4 fixed-wing facts used on both ends of the link, defined once: the custom-mode encoding,
the mode names, the offboard-loss fallbacks (COM_OBL_RC_ACT) and the parameters with their
defaults. Each value names the PX4 source it comes from (repository ``PX4/PX4-Autopilot``);
``docs/reference/px4.md`` lists every behaviour of the ``px4`` profile with its source and test.
"""

from vehicles.mavlink_profile import MODES as ARDUPLANE_MODES

# src/modules/commander/px4_custom_mode.h, enum PX4_CUSTOM_MAIN_MODE and PX4_CUSTOM_SUB_MODE_AUTO.
MAIN_MANUAL, MAIN_ALTCTL, MAIN_POSCTL, MAIN_AUTO, MAIN_ACRO, MAIN_OFFBOARD, MAIN_STABILIZED = 1, 2, 3, 4, 5, 6, 7
SUB_AUTO_LOITER, SUB_AUTO_MISSION, SUB_AUTO_RTL, SUB_AUTO_LAND = 3, 4, 5, 6


def custom_mode(main: int, sub: int = 0) -> int:
    """HEARTBEAT.custom_mode of ``(main, sub)``: ``union px4_custom_mode`` is
    ``{uint16 reserved; uint8 main_mode; uint8 sub_mode}`` little-endian, so main << 16, sub << 24."""
    return (main << 16) | (sub << 24)


def split_custom_mode(value: int) -> tuple[int, int]:
    """``(main, sub)`` of a PX4 custom_mode."""
    return (int(value) >> 16) & 0xFF, (int(value) >> 24) & 0xFF


# The PX4 modes this profile flies, by the names QGroundControl and MAVSDK show, and what each
# does here, as the ArduPlane-numbered behaviour the shared navigator flies:
# MANUAL and STABILIZED: wings level; ALTCTL/POSCTL with centred sticks: wings level, height
# held (FixedwingPositionControl: straight on, no pilot here); AUTO.LOITER (Hold): circle where
# it is at NAV_LOITER_RAD; AUTO.RTL: circle home at RTL_RETURN_ALT; OFFBOARD: the setpoints.
MODES: dict[str, int] = {
    "MANUAL": custom_mode(MAIN_MANUAL),
    "ALTCTL": custom_mode(MAIN_ALTCTL),
    "POSCTL": custom_mode(MAIN_POSCTL),
    "AUTO.LOITER": custom_mode(MAIN_AUTO, SUB_AUTO_LOITER),
    "AUTO.RTL": custom_mode(MAIN_AUTO, SUB_AUTO_RTL),
    "OFFBOARD": custom_mode(MAIN_OFFBOARD),
    "STABILIZED": custom_mode(MAIN_STABILIZED),
}
MODE_NAMES: dict[int, str] = {number: name for name, number in MODES.items()}
OFFBOARD = MODES["OFFBOARD"]

_A = ARDUPLANE_MODES
BEHAVIOUR: dict[int, int] = {
    MODES["MANUAL"]: _A["MANUAL"],
    MODES["ALTCTL"]: _A["FBWA"],
    MODES["POSCTL"]: _A["FBWA"],
    MODES["STABILIZED"]: _A["FBWA"],
    MODES["AUTO.LOITER"]: _A["LOITER"],
    MODES["AUTO.RTL"]: _A["RTL"],
    MODES["OFFBOARD"]: _A["GUIDED"],
}
# What the shared core asks for (a fence breach or a command wants RTL, LOITER ...) in PX4's modes.
PX4_MODE_OF: dict[int, int] = {
    _A["MANUAL"]: MODES["MANUAL"],
    _A["FBWA"]: MODES["STABILIZED"],
    _A["CIRCLE"]: MODES["AUTO.LOITER"],
    _A["LOITER"]: MODES["AUTO.LOITER"],
    _A["AUTO"]: MODES["AUTO.LOITER"],
    _A["RTL"]: MODES["AUTO.RTL"],
    _A["GUIDED"]: MODES["OFFBOARD"],
}

# src/modules/commander/failsafe/failsafe.cpp Failsafe::fromOffboardLossActParam: COM_OBL_RC_ACT
# 0 Position (default), 1 Altitude, 2 Stabilized (manual), 3 Return, 4 Land, 5 Hold, 6 Terminate,
# 7 Disarm. Land, Terminate and Disarm are not flown here (no ground): refused as values.
OBL_POSCTL, OBL_ALTCTL, OBL_STAB, OBL_RTL, OBL_LAND, OBL_HOLD = 0, 1, 2, 3, 4, 5
OBL_FALLBACK: dict[int, str] = {
    OBL_POSCTL: "POSCTL",
    OBL_ALTCTL: "ALTCTL",
    OBL_STAB: "STABILIZED",
    OBL_RTL: "AUTO.RTL",
    OBL_HOLD: "AUTO.LOITER",
}
OBL_WORDS: dict[int, str] = {
    OBL_POSCTL: "Position mode (straight on, height held)",
    OBL_ALTCTL: "Altitude mode (straight on, height held)",
    OBL_STAB: "Stabilized (wings level)",
    OBL_RTL: "Return (circle home)",
    OBL_LAND: "Land",
    OBL_HOLD: "Hold (circle where it is)",
}

# The firmware the vehicle reports in AUTOPILOT_VERSION (PX4 v1.15.0, FIRMWARE_VERSION_TYPE_OFFICIAL).
FIRMWARE_VERSION = (1 << 24) | (15 << 16) | (0 << 8) | 255

# Thrust model of our OFFBOARD attitude flight (ours; PX4's plant is the real airframe): the
# thrust FW_THR_TRIM holds FW_AIRSPD_TRIM level; less thrust slows down and sinks, up to
# FW_T_SINK_MAX at zero thrust (a glide), more speeds up towards FW_AIRSPD_MAX.
THRUST_SINK_PARAM = "FW_T_SINK_MAX"

# PX4's defaults (src/modules/fw_pos_control/fw_path_navigation_params.c and
# fw_pos_control_params.c, src/modules/fw_att_control/fw_att_control_params.c,
# src/modules/commander/commander_params.c, src/modules/navigator/rtl_params.c,
# navigator_params.c) of the parameters our vehicle has. Airspeeds, the roll limit and the
# RTL altitude come from the scenario's airframe and altitude (the vehicle fills them in).
DEFAULTS: dict[str, float] = {
    "FW_R_LIM": 50.0,
    "FW_P_LIM_MAX": 30.0,
    "FW_P_LIM_MIN": -30.0,
    "FW_THR_TRIM": 0.6,
    "FW_THR_MIN": 0.0,
    "FW_THR_MAX": 1.0,
    "FW_T_SINK_MAX": 5.0,
    "COM_OF_LOSS_T": 1.0,
    "COM_OBL_RC_ACT": float(OBL_POSCTL),
    # commander_params.c: RC loss -> Return after COM_RC_LOSS_T 0.5 s; GCS loss off (NAV_DLL_ACT
    # 0) with COM_DL_LOSS_T 10 s; no exceptions; RC or joystick, first kept (3); Hold 5 s first.
    "NAV_RCL_ACT": 2.0,
    "NAV_DLL_ACT": 0.0,
    "COM_RC_LOSS_T": 0.5,
    "COM_DL_LOSS_T": 10.0,
    "COM_RCL_EXCEPT": 0.0,
    "COM_DLL_EXCEPT": 0.0,
    "COM_RC_IN_MODE": 3.0,
    "COM_FAIL_ACT_T": 5.0,
    "NAV_LOITER_RAD": 80.0,
    "RTL_RETURN_ALT": 60.0,
    # src/modules/navigator/geofence_params.c: GF_ACTION 2 (Hold); no distance limits by default.
    "GF_ACTION": 2.0,
    "GF_MAX_HOR_DIST": 0.0,
    "GF_MAX_VER_DIST": 0.0,
}
GF_NONE, GF_WARN, GF_HOLD, GF_RTL = 0, 1, 2, 3

# What the endpoint's shared core reads by ArduPlane's names, in PX4's (a name) or as a fixed
# value (a float: PX4 has no such parameter here; its geofence GF_* is not emulated).
CORE_ALIASES: dict[str, str | float] = {
    "ROLL_LIMIT_DEG": "FW_R_LIM",
    "PTCH_LIM_MAX_DEG": "FW_P_LIM_MAX",
    "PTCH_LIM_MIN_DEG": "FW_P_LIM_MIN",
    "AIRSPEED_MIN": "FW_AIRSPD_MIN",
    "AIRSPEED_MAX": "FW_AIRSPD_MAX",
    "AIRSPEED_CRUISE": "FW_AIRSPD_TRIM",
    "WP_LOITER_RAD": "NAV_LOITER_RAD",
    "RTL_ALTITUDE": "RTL_RETURN_ALT",
    "RTL_RADIUS": 0.0,  # RTL circles at NAV_LOITER_RAD
    "FENCE_ENABLE": 0.0,
    "FENCE_TYPE": 0.0,
    "FENCE_ACTION": 0.0,
}

# The parameters the agent reads from a PX4 (mission.link.px4): limits, airspeeds, the
# offboard-loss timeout and fallback, and the trim thrust it starts its speed hold from.
AGENT_READS = (
    "FW_R_LIM", "FW_P_LIM_MAX", "FW_P_LIM_MIN", "FW_AIRSPD_MIN", "FW_AIRSPD_MAX", "FW_AIRSPD_TRIM",
    "FW_THR_TRIM", "FW_THR_MIN", "FW_THR_MAX", "COM_OF_LOSS_T", "COM_OBL_RC_ACT", "NAV_LOITER_RAD", "RTL_RETURN_ALT",
    "GF_ACTION", "GF_MAX_HOR_DIST", "GF_MAX_VER_DIST",
)  # fmt: skip
