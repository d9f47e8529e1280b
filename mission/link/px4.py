"""The agent's PX4 profile: how it takes and flies a PX4 fixed-wing (docs/reference/px4.md).

- Modes by PX4's names, switched with DO_SET_MODE (param2 main mode, param3 sub mode:
  ``Commander::handle_command``); OFFBOARD is the one the agent steers in.
- Steering: SET_ATTITUDE_TARGET with the whole attitude and thrust (type_mask 7: body rates
  ignored, attitude and throttle used). The roll is the agent's bank; the pitch and thrust are
  its own speed and height hold (:mod:`mission.link.px4_hold`), because an attitude setpoint
  bypasses TECS. ArduPlane's roll-only mask 198 would be ignored by PX4 and be no proof of life
  (``mavlink_receiver.cpp`` ``handle_message_set_attitude_target``).
- The start: setpoints stream (PRIME_HZ) for PRIME_S before the switch, as PX4 requires
  (``offboardCheck.cpp``: offboard is available only while the last setpoint is younger than
  COM_OF_LOSS_T), and keep streaming (a primer thread) until the control loop's first setpoint;
  OFFBOARD is confirmed by ACK and then by a heartbeat showing it; then ``before_arm``, arm.
- Speed and height: PX4 has no 43000/43001 (UNSUPPORTED): they set the hold's targets instead.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, TypeVar

from mission.errors import CommandRejected, MissionError
from mission.link.guided import REQUIRED_STREAMS
from mission.link.px4_hold import HoldLimits, SpeedHeightHold, quaternion
from vehicles.limits import bank_from_turn_rate
from vehicles.mavlink_profile import AUTOPILOT_COMPONENT, mavlink
from vehicles.px4 import facts

if TYPE_CHECKING:
    from mission.link.mavlink_link import MavlinkVehicleLink

M = mavlink
T = TypeVar("T")
ATTITUDE_THRUST_MASK = (
    M.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
    | M.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
    | M.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE
)  # 7
PRIME_S = 1.0  # wall seconds of setpoints before the switch (PX4: "the stream should be active")
PRIME_HZ = 10.0  # the primer's rate (PX4's proof of life needs >= 2 Hz)


class Px4Steering:
    """Attitude + thrust setpoints: the bank from the agent, pitch and thrust from its hold."""

    def __init__(self, io, telemetry):
        self._io = io
        self._telemetry = telemetry
        self.hold = SpeedHeightHold()
        self.sent = 0
        self._lock = threading.Lock()
        self._taken_over = threading.Event()  # the control loop sends its own now
        self._primer: threading.Thread | None = None
        self._kept_alive_s = -math.inf
        self._last_bank = 0.0  # the last bank the control loop sent
        self._last_sent_wall = -math.inf
        self._taken_over_wall = math.inf

    def send_bank(self, bank_rad: float) -> None:
        if not self._taken_over.is_set():
            self._taken_over_wall = time.monotonic()
            self._taken_over.set()
        self._last_bank = float(bank_rad)
        self._send(bank_rad)

    def send_turn_rate(self, u_radps: float, speed_mps: float | None = None) -> None:
        if speed_mps is None:
            state = self._telemetry.state
            if state is None:
                raise MissionError(f"system {self._io.system_id}: no telemetry yet, give speed_mps")
            speed_mps = state.airspeed_mps
        self.send_bank(float(bank_from_turn_rate(u_radps, speed_mps)))

    def send_yaw_rate(self, u_radps: float) -> None:
        """PX4 fixed-wing flies no yaw-rate-only setpoint (it would be ignored): the turn rate as a bank."""
        self.send_turn_rate(u_radps)

    def keep_alive(self, bank_rad: float, now_s: float) -> None:
        """While the agent does not steer (a pilot's override, its own hand-over): the setpoint
        at most at PRIME_HZ as proof of life only. PX4 flies it in OFFBOARD alone
        (``handle_message_set_attitude_target``), and without it OFFBOARD is refused
        (offboardCheck.cpp): with it, an operator who selects OFFBOARD gives the agent control back."""
        if now_s - self._kept_alive_s < 1.0 / PRIME_HZ:
            return
        self._kept_alive_s = now_s
        self._send(bank_rad)

    def _send(self, bank_rad: float) -> None:
        state = self._telemetry.state
        with self._lock:
            if state is None:
                pitch, thrust, yaw = 0.0, self.hold.limits.thr_trim, 0.0
            else:
                pitch, thrust = self.hold.step(state.time_s, state.position_enu_m[2], state.airspeed_mps)
                yaw = math.pi / 2 - state.gamma_rad  # MAVLink yaw: clockwise from north
        io = self._io
        self._last_sent_wall = time.monotonic()
        q = quaternion(float(bank_rad), pitch, yaw)
        io.send(
            M.MAVLink_set_attitude_target_message(
                io.ms(), io.system_id, AUTOPILOT_COMPONENT, ATTITUDE_THRUST_MASK, q, 0.0, 0.0, 0.0, thrust
            )
        )
        self.sent += 1

    def prime(self) -> None:
        """Stream wings-level setpoints (with the hold) at PRIME_HZ until the control loop sends
        its own (again after a hand-over: the primer of a take-back), and for PRIME_S after that
        fill any gap longer than a primer period with the loop's last bank: a control loop's
        first second (its subscriptions, its first ticks) can stall longer than COM_OF_LOSS_T of
        a time-scaled vehicle, and PX4 would leave OFFBOARD at once. A loop that stops later is
        lost to PX4 as it should be."""
        if self._primer is not None and self._primer.is_alive():
            return
        self._taken_over.clear()
        self._taken_over_wall = math.inf
        period = 1.0 / PRIME_HZ

        def run():
            while not self._io.closed and time.monotonic() < self._taken_over_wall + PRIME_S:
                if not self._taken_over.is_set():
                    self._send(0.0)
                    self._taken_over.wait(period)
                    continue
                if time.monotonic() - self._last_sent_wall >= period:
                    self._send(self._last_bank)  # a gap in the loop's first second
                time.sleep(period / 2)

        self._primer = threading.Thread(target=run, name=f"px4-primer-{self._io.system_id}", daemon=True)
        self._primer.start()


class Px4Profile:
    """What differs for a PX4 fixed-wing behind the ``VehicleLink`` seam."""

    name = "px4"
    steer_mode = "OFFBOARD"
    mode_names = facts.MODE_NAMES

    def steering(self, link) -> Px4Steering:
        return Px4Steering(link, link.telemetry)

    def set_mode(self, link: MavlinkVehicleLink, mode: str | int, timeout_s: float = 3.0) -> None:
        custom = facts.MODES.get(mode.upper()) if isinstance(mode, str) else int(mode)
        if custom is None:
            raise MissionError(f"unknown PX4 mode {mode!r} (known: {', '.join(facts.MODES)})")
        main, sub = facts.split_custom_mode(custom)
        link.commands.command_long(
            M.MAV_CMD_DO_SET_MODE, (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, main, sub), f"set_mode({mode})", timeout_s
        )

    def set_airspeed(self, link, speed_mps: float, timeout_s: float = 3.0) -> None:
        link.steering.hold.speed_mps = float(speed_mps)

    def set_altitude(self, link, altitude_m: float, timeout_s: float = 3.0) -> None:
        link.steering.hold.height_m = float(altitude_m)

    def keep_alive(self, link, bank_rad: float, now_s: float) -> None:
        link.steering.keep_alive(bank_rad, now_s)

    def hold_limits(self, link, timeout_s: float = 15.0) -> HoldLimits:
        """The pitch and thrust limits and the airspeed schedule from the vehicle's own parameters
        (PX4's defaults if absent; without FW_AIRSPD_* the hold's thrust is linear in airspeed)."""
        known = link.params.known(timeout_s)
        d = HoldLimits()
        return HoldLimits(
            known.get("FW_P_LIM_MIN", d.pitch_min_deg),
            known.get("FW_P_LIM_MAX", d.pitch_max_deg),
            known.get("FW_THR_MIN", d.thr_min),
            known.get("FW_THR_TRIM", d.thr_trim),
            known.get("FW_THR_MAX", d.thr_max),
            known.get("FW_AIRSPD_MIN"),
            known.get("FW_AIRSPD_TRIM"),
            known.get("FW_AIRSPD_MAX"),
        )

    # The agent's own hand-over (a long safe hold) leaves the vehicle in Hold: not an override.
    hand_over_mode = "AUTO.LOITER"

    def hand_over(
        self,
        link: MavlinkVehicleLink,
        east_m: float,
        north_m: float,
        altitude_m: float,
        radius_m: float,
        ccw: bool,
        timeout_s: float = 3.0,
    ) -> None:
        """DO_REPOSITION with the CHANGE_MODE flag (Commander takes no other): Hold about
        ``(east, north)`` at ``altitude_m`` above home, sent AMSL (the navigator reads param7 so,
        whatever the frame), at the vehicle's NAV_LOITER_RAD, clockwise: a PX4 reposition carries
        no radius or direction, so ``radius_m`` and ``ccw`` are not PX4's to take. Without it the
        stopped setpoints would give COM_OBL_RC_ACT's mode, a straight-on Position mode by default."""
        del radius_m, ccw
        lat, lon, alt = link.frame.to_geodetic(east_m, north_m, altitude_m)
        link.commands.command_int(
            M.MAV_CMD_DO_REPOSITION,
            M.MAV_FRAME_GLOBAL_INT,
            (-1.0, float(M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE), 0.0, math.nan),
            int(round(lat * 1e7)),
            int(round(lon * 1e7)),
            float(alt),
            name=f"reposition(Hold at {altitude_m:g} m)",
            timeout_s=timeout_s,
        )

    def take_back(self, link: MavlinkVehicleLink, timeout_s: float = 3.0) -> None:
        """After the agent's own hand-over: what a start runs before it arms, setpoints for
        PRIME_S, OFFBOARD, confirmed by a heartbeat showing it."""
        link.steering.prime()
        time.sleep(PRIME_S)
        self.set_mode(link, "OFFBOARD", timeout_s)
        link.wait_heartbeat(lambda hb: hb.custom_mode == facts.OFFBOARD, max(timeout_s, 3.0))

    def take_control(
        self,
        link: MavlinkVehicleLink,
        speed_mps: float,
        altitude_m: float,
        timeout_s: float = 3.0,
        *,
        stream_rates_hz: Mapping[int, float] | None = None,
        before_arm: Callable[[], T] | None = None,
    ) -> T | None:
        """Streams, the hold's targets, setpoints for PRIME_S, OFFBOARD (ACK, then a heartbeat
        showing it), ``before_arm()``, arm. Returns what ``before_arm`` returned."""
        for msgid, hz in (stream_rates_hz or {}).items():
            try:
                link.set_message_interval(msgid, hz, timeout_s)
            except CommandRejected:
                if msgid in REQUIRED_STREAMS:
                    raise
        steering: Px4Steering = link.steering
        steering.hold.limits = self.hold_limits(link)
        self.set_airspeed(link, speed_mps)
        self.set_altitude(link, altitude_m)
        steering.prime()
        time.sleep(PRIME_S)
        self.set_mode(link, "OFFBOARD", timeout_s)
        link.wait_heartbeat(lambda hb: hb.custom_mode == facts.OFFBOARD, max(timeout_s, 3.0))
        gathered = before_arm() if before_arm is not None else None
        link.arm(timeout_s)
        return gathered
