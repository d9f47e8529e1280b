"""The agent's GUIDED start sequence: the one place that takes control of a vehicle.

Each step is a confirmed command (:mod:`mission.link.commands`); the order is what lets a swarm
arm together (see :func:`prepare_guided`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Protocol, TypeVar

from mission.errors import CommandRejected
from vehicles.mavlink_profile import mavlink

M = mavlink
T = TypeVar("T")
# The control loop's own inputs: a refused rate for one of these fails the start.
REQUIRED_STREAMS = (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, M.MAVLINK_MSG_ID_ATTITUDE)


class GuidedCommands(Protocol):
    """The commands the start sequence sends (``MavlinkVehicleLink`` has them)."""

    def set_mode(self, mode: str, timeout_s: float = 3.0) -> None: ...

    def set_message_interval(self, msgid: int, rate_hz: float, timeout_s: float = 3.0) -> None: ...

    def set_airspeed(self, speed_mps: float, timeout_s: float = 3.0) -> None: ...

    def set_altitude(self, altitude_m: float, timeout_s: float = 3.0) -> None: ...

    def arm(self, timeout_s: float = 3.0) -> None: ...


def prepare_guided(
    link: GuidedCommands,
    speed_mps: float,
    altitude_m: float,
    timeout_s: float = 3.0,
    *,
    stream_rates_hz: Mapping[int, float] | None = None,
    before_arm: Callable[[], T] | None = None,
) -> T | None:
    """GUIDED, the telemetry streams ``stream_rates_hz`` (message id -> Hz, if given), airspeed
    and altitude, ``before_arm()`` (if given), arm; each step confirmed. A refused rate fails the
    sequence only for the control loop's own inputs (GLOBAL_POSITION_INT, ATTITUDE); for any
    other stream it only costs bytes.

    Everything but arming comes first, so callers that gather at ``before_arm`` (``mission
    start --wait-for-swarm``) arm within one command round trip of each other. An autopilot
    that takes airspeed/altitude only when armed gets them again after arming. Returns what
    ``before_arm`` returned (None without it).
    """
    link.set_mode("GUIDED", timeout_s)
    for msgid, hz in (stream_rates_hz or {}).items():
        try:
            link.set_message_interval(msgid, hz, timeout_s)
        except CommandRejected:
            if msgid in REQUIRED_STREAMS:
                raise
    try:
        link.set_airspeed(speed_mps, timeout_s)
        link.set_altitude(altitude_m, timeout_s)
        speed_set = True
    except CommandRejected:
        speed_set = False
    gathered = before_arm() if before_arm is not None else None
    link.arm(timeout_s)
    if not speed_set:
        link.set_airspeed(speed_mps, timeout_s)
        link.set_altitude(altitude_m, timeout_s)
    return gathered
