"""The MAVLink command protocol: COMMAND_LONG / COMMAND_INT, each confirmed by its COMMAND_ACK.

An unanswered command is sent again with ``confirmation + 1`` every ``RESEND_S`` until an ACK or
the timeout; MAV_RESULT_IN_PROGRESS extends the wait to the timeout. Any result other than
ACCEPTED raises ``CommandRejected`` naming the call ("set_mode(GUIDED)") and the result.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

from mission.errors import CommandRejected, LinkTimeout, MissionError
from vehicles.mavlink_profile import (
    AUTOPILOT_COMPONENT,
    FORCE_DISARM_MAGIC,
    MAV_CMD_GUIDED_CHANGE_ALTITUDE,
    MAV_CMD_GUIDED_CHANGE_SPEED,
    MODES,
    RESULT_NAMES,
    mavlink,
)

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

    from mission.link.connection import MavlinkConnection

M = mavlink
RESEND_S = 1.0  # command protocol: resend an unanswered command after this long


class Commands:
    """Commands to the vehicle over ``io``; ACKs addressed to ``source`` (our system, component)
    or broadcast are taken in."""

    def __init__(self, io: MavlinkConnection, source: tuple[int, int]):
        self._io = io
        self._source = source
        self._acks: dict[int, Any] = {}  # command -> its latest COMMAND_ACK (under io.cond)
        io.on("COMMAND_ACK", self._on_ack)

    def _on_ack(self, msg) -> None:
        if msg.target_system in (0, self._source[0]) and msg.target_component in (0, self._source[1]):
            self._acks[msg.command] = msg

    # --- the named commands ------------------------------------------------------------------
    def set_mode(self, mode: str | int, timeout_s: float = 3.0) -> None:
        """Switch to an ArduPlane mode by name ("GUIDED") and confirm by ACK."""
        if isinstance(mode, str):
            if mode.upper() not in MODES:
                raise MissionError(f"unknown ArduPlane mode {mode!r} (known: {', '.join(MODES)})")
            number = MODES[mode.upper()]
        else:
            number = int(mode)
        self.command_long(
            M.MAV_CMD_DO_SET_MODE, (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, number), f"set_mode({mode})", timeout_s
        )

    def arm(self, timeout_s: float = 3.0) -> None:
        self.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, (1,), "arm()", timeout_s)

    def disarm(self, force: bool = False, timeout_s: float = 3.0) -> None:
        self.command_long(
            M.MAV_CMD_COMPONENT_ARM_DISARM, (0, FORCE_DISARM_MAGIC if force else 0), "disarm()", timeout_s
        )

    def set_airspeed(self, speed_mps: float, timeout_s: float = 3.0) -> None:
        """MAV_CMD_GUIDED_CHANGE_SPEED (43000), airspeed, maximum acceleration. GUIDED only."""
        self.command_long(
            MAV_CMD_GUIDED_CHANGE_SPEED,
            (M.SPEED_TYPE_AIRSPEED, speed_mps, 0),
            f"set_airspeed({speed_mps:g})",
            timeout_s,
        )

    def send_airspeed(self, speed_mps: float, accel_mps2: float = 0.0) -> None:
        """MAV_CMD_GUIDED_CHANGE_SPEED (43000) as COMMAND_INT, airspeed at most ``accel_mps2`` per
        second (0: the autopilot's own), sent without waiting: the ground-speed hold's setpoint in
        flight (docs/guides/wind.md). Its ACK is taken in and not waited for; a refusal shows as
        the airspeed not following."""
        io = self._io
        if not io.is_open:
            raise MissionError(f"send_airspeed: link to system {io.system_id} is not connected")
        io.send(
            M.MAVLink_command_int_message(
                io.system_id, AUTOPILOT_COMPONENT, M.MAV_FRAME_GLOBAL, MAV_CMD_GUIDED_CHANGE_SPEED, 0, 0,
                float(M.SPEED_TYPE_AIRSPEED), float(speed_mps), float(accel_mps2), 0.0, 0, 0, 0.0,
            )
        )  # fmt: skip

    def set_altitude(self, altitude_m: float, timeout_s: float = 3.0) -> None:
        """MAV_CMD_GUIDED_CHANGE_ALTITUDE (43001) as COMMAND_INT, relative to home. GUIDED only."""
        self.command_int(
            MAV_CMD_GUIDED_CHANGE_ALTITUDE,
            M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
            z=float(altitude_m),
            name=f"set_altitude({altitude_m:g})",
            timeout_s=timeout_s,
        )

    def reposition(
        self, lat_deg: float, lon_deg: float, altitude_m: float, radius_m: float, ccw: bool, timeout_s: float = 3.0
    ) -> None:
        """MAV_CMD_DO_REPOSITION as COMMAND_INT (ArduPlane handles it only so:
        GCS_MAVLink_Plane.cpp ``handle_command_int_do_reposition``), altitude relative to home:
        the location becomes the GUIDED target; ``radius_m`` > 0 its loiter radius and ``ccw`` its
        direction (``ModeGuided::set_radius_and_direction``). GUIDED only (no CHANGE_MODE flag:
        the agent never switches the mode itself here)."""
        self.command_int(
            M.MAV_CMD_DO_REPOSITION,
            M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            (-1.0, 0.0, float(radius_m), 1.0 if ccw else 0.0),
            int(round(lat_deg * 1e7)),
            int(round(lon_deg * 1e7)),
            float(altitude_m),
            name=f"reposition(r={radius_m:.0f} m, {'ccw' if ccw else 'cw'}, {altitude_m:g} m)",
            timeout_s=timeout_s,
        )

    def set_message_interval(self, msgid: int, rate_hz: float, timeout_s: float = 3.0) -> None:
        interval_us = -1 if rate_hz <= 0 else int(1e6 / rate_hz)
        self.command_long(
            M.MAV_CMD_SET_MESSAGE_INTERVAL, (msgid, interval_us), f"set_message_interval({msgid})", timeout_s
        )

    def request_message(self, msgid: int, timeout_s: float = 3.0):
        """REQUEST_MESSAGE and return the message that follows the ACK."""
        io = self._io
        name = M.mavlink_map[msgid].msgname if msgid in M.mavlink_map else str(msgid)
        with io.expecting(name):
            self.command_long(M.MAV_CMD_REQUEST_MESSAGE, (msgid,), f"request_message({name})", timeout_s)
            found = io.wait_for(lambda: (msg := io.latest_message(name)) is not None and (msg,), timeout_s)
            if not found:
                raise LinkTimeout(f"system {io.system_id} acked request_message({name}) but sent none")
            return found[0]

    # --- the protocol ------------------------------------------------------------------------
    def command_long(
        self, command: int, params: Sequence[float] = (), name: str | None = None, timeout_s: float = 3.0
    ) -> int:
        p = [float(v) for v in params] + [0.0] * (7 - len(params))
        system_id = self._io.system_id

        def build(confirmation):
            return M.MAVLink_command_long_message(system_id, AUTOPILOT_COMPONENT, command, confirmation, *p)

        return self._command(command, build, name or f"command {command}", timeout_s)

    def command_int(
        self,
        command: int,
        frame: int,
        params: Sequence[float] = (),
        x: int = 0,
        y: int = 0,
        z: float = 0.0,
        name: str | None = None,
        timeout_s: float = 3.0,
    ) -> int:
        p = [float(v) for v in params] + [0.0] * (4 - len(params))
        system_id = self._io.system_id

        def build(_confirmation):
            return M.MAVLink_command_int_message(system_id, AUTOPILOT_COMPONENT, frame, command, 0, 0, *p, x, y, z)

        return self._command(command, build, name or f"command {command}", timeout_s)

    def _command(self, command: int, build: Callable[[int], Any], name: str, timeout_s: float) -> int:
        io = self._io
        if not io.is_open:
            raise MissionError(f"{name}: link to system {io.system_id} is not connected")
        deadline = time.monotonic() + timeout_s
        with io.cond:
            self._acks.pop(command, None)
        confirmation = 0
        while True:
            io.send(build(confirmation))
            resend_at = min(deadline, time.monotonic() + RESEND_S)
            io.wait_for(lambda: command in self._acks, max(0.0, resend_at - time.monotonic()))
            with io.cond:
                ack = self._acks.pop(command, None)
            while ack is not None and ack.result == M.MAV_RESULT_IN_PROGRESS:
                io.wait_for(lambda: command in self._acks, max(0.0, deadline - time.monotonic()))
                with io.cond:
                    ack = self._acks.pop(command, None)
            if ack is not None:
                if ack.result == M.MAV_RESULT_ACCEPTED:
                    return ack.result
                raise CommandRejected(name, ack.result, RESULT_NAMES.get(ack.result, "unknown result"))
            io.check()
            if time.monotonic() >= deadline:
                raise LinkTimeout(f"{name}: no COMMAND_ACK from system {io.system_id} within {timeout_s:g} s")
            confirmation = min(confirmation + 1, 255)
