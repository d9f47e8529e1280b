"""The steering send path: one SET_ATTITUDE_TARGET per control tick, never waiting for anything.

Signs: bank + right wing down; turn rate ``u`` + left (MAVLink's yaw rate is + clockwise).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from mission.errors import MissionError
from vehicles.limits import bank_from_turn_rate
from vehicles.mavlink_profile import (
    AUTOPILOT_COMPONENT,
    BANK_SETPOINT_MASK,
    FULL_ATTITUDE_MASK,
    TURN_RATE_SETPOINT_MASK,
    mavlink,
)

if TYPE_CHECKING:
    from mission.link.connection import MavlinkConnection
    from mission.link.telemetry import Telemetry

M = mavlink


class Steering:
    """Setpoints to the vehicle over ``io``; ``telemetry`` gives the airspeed when a turn rate
    comes without one. ``full_attitude``: send the whole attitude (pitch and yaw level) rather
    than the bank alone."""

    def __init__(self, io: MavlinkConnection, telemetry: Telemetry, full_attitude: bool = False):
        self._io = io
        self._telemetry = telemetry
        self._bank_mask = FULL_ATTITUDE_MASK if full_attitude else BANK_SETPOINT_MASK
        self.sent = 0  # setpoints sent

    def send_bank(self, bank_rad: float) -> None:
        """SET_ATTITUDE_TARGET carrying ``bank_rad`` (+ right) as the roll of q."""
        io = self._io
        half = 0.5 * float(bank_rad)
        q = [math.cos(half), math.sin(half), 0.0, 0.0]
        io.send(
            M.MAVLink_set_attitude_target_message(
                io.ms(), io.system_id, AUTOPILOT_COMPONENT, self._bank_mask, q, 0.0, 0.0, 0.0, 0.0
            )
        )
        self.sent += 1

    def send_turn_rate(self, u_radps: float, speed_mps: float | None = None) -> None:
        """Turn-rate command (+ left) sent as the coordinated bank ``phi = -atan(u*V/g)``."""
        if speed_mps is None:
            state = self._telemetry.state
            if state is None:
                raise MissionError(f"system {self._io.system_id}: no telemetry yet, give speed_mps")
            speed_mps = state.airspeed_mps
        self.send_bank(float(bank_from_turn_rate(u_radps, speed_mps)))

    def send_yaw_rate(self, u_radps: float) -> None:
        """Body-rate form: attitude ignored, yaw rate = turn rate (sent + clockwise, MAVLink sign)."""
        io = self._io
        io.send(
            M.MAVLink_set_attitude_target_message(
                io.ms(),
                io.system_id,
                AUTOPILOT_COMPONENT,
                TURN_RATE_SETPOINT_MASK,
                [1.0, 0, 0, 0],
                0.0,
                0.0,
                -float(u_radps),
                0.0,
            )
        )
        self.sent += 1
