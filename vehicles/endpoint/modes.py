"""Modes and arming, as ArduPlane decides them. Pure: results and flags, no state of its own.

Results follow ArduPilot's ``GCS_MAVLINK::_set_mode_common`` and ``handle_command_component_arm_disarm``.
"""

import math

from vehicles.mavlink_profile import FORCE_DISARM_MAGIC, MODE_NAMES, MODES
from vehicles.mavlink_profile import mavlink as M

MANUAL, CIRCLE, FBWA, AUTO, RTL, LOITER, GUIDED = (
    MODES[name] for name in ("MANUAL", "CIRCLE", "FBWA", "AUTO", "RTL", "LOITER", "GUIDED")
)
# Modes in which the autopilot flies a circle of its own (RTL and AUTO-without-mission circle home).
SELF_LOITER_MODES = frozenset({LOITER, RTL, AUTO})


def base_mode(mode: int, armed: bool) -> int:
    """HEARTBEAT ``base_mode`` flags for an ArduPlane in ``mode``."""
    flags = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    if mode == MANUAL:
        flags |= M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
    elif mode == FBWA:
        flags |= M.MAV_MODE_FLAG_STABILIZE_ENABLED
    else:
        flags |= M.MAV_MODE_FLAG_GUIDED_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED
    if armed:
        flags |= M.MAV_MODE_FLAG_SAFETY_ARMED
    return flags


def set_mode_result(base: float, custom: float) -> int:
    """MAV_RESULT of a mode change to ``(base_mode, custom_mode)`` (both may come as floats from a
    COMMAND_LONG): no custom-mode flag or not a number -> DENIED, unknown mode -> FAILED."""
    if not (_is_whole(base) and _is_whole(custom)):
        return M.MAV_RESULT_DENIED
    if not int(base) & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return M.MAV_RESULT_DENIED
    if int(custom) not in MODE_NAMES:
        return M.MAV_RESULT_FAILED  # ArduPilot: set_mode() failed
    return M.MAV_RESULT_ACCEPTED


def arm_disarm_result(p1: float, p2: float, armed: bool) -> tuple[int, bool | None]:
    """``(MAV_RESULT, new armed state or None for no change)`` of MAV_CMD_COMPONENT_ARM_DISARM.

    ArduPlane refuses a ground station's disarm while flying unless forced with 21196; our
    aircraft always fly."""
    if p1 == 1.0:
        return M.MAV_RESULT_ACCEPTED, (None if armed else True)
    if p1 == 0.0:
        if not armed:
            return M.MAV_RESULT_ACCEPTED, None
        if p2 != FORCE_DISARM_MAGIC:
            return M.MAV_RESULT_FAILED, None
        return M.MAV_RESULT_ACCEPTED, False
    return M.MAV_RESULT_UNSUPPORTED, None


def _is_whole(value: float) -> bool:
    return math.isfinite(value) and value == int(value) and 0 <= value < 2**32
