"""``VehicleLink`` over MAVLink (pymavlink codec, our sockets), for ArduPlane-like vehicles.

A thin composition of one connection and its protocols, one module each:

- :mod:`mission.link.connection`: the sockets, the receive thread or ``inline()`` reads, waits,
  sends and our 1 Hz HEARTBEAT;
- :mod:`mission.link.pinning`: which frames are the vehicle's (its id, component and address);
- :mod:`mission.link.telemetry`: HEARTBEAT, GLOBAL_POSITION_INT + ATTITUDE -> ``VehicleState``,
  STATUSTEXT;
- :mod:`mission.link.commands`: COMMAND_LONG / COMMAND_INT confirmed by COMMAND_ACK;
- :mod:`mission.link.parameters`: parameter reads and writes;
- :mod:`mission.link.steering`: the setpoint send path;
- :mod:`mission.link.guided`: the GUIDED start sequence.

Link loss is judged on the wall clock (no HEARTBEAT for 3 s), everything else uses the
vehicle's own time stamps.
"""

from __future__ import annotations

import collections
import time
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any, TypeVar

from mission.errors import LinkLost, LinkTimeout, WrongVehicle
from mission.link.autopilot import ArduPlaneProfile, profile_for
from mission.link.base import VehicleInfo, VehicleLink, VehicleState
from mission.link.commands import Commands
from mission.link.connection import MavlinkConnection
from mission.link.frames import EnuFrame
from mission.link.parameters import Parameters
from mission.link.telemetry import Telemetry
from vehicles.mavlink_profile import COMPANION_COMPONENT, HEARTBEAT_TIMEOUT_S, mavlink

M = mavlink
T = TypeVar("T")


class MavlinkVehicleLink(MavlinkConnection):
    """The agent's end of one aircraft's MAVLink link.

    ``url`` in pymavlink form (``udpout:127.0.0.1:14550`` to a vehicle on ``udpin``, or
    ``udpin:0.0.0.0:14550`` for a vehicle that streams to us). ``origin`` is the scenario's
    geodetic origin (``Origin`` or ``EnuFrame``): telemetry is delivered in ENU about it.
    The protocols are also reachable as ``commands``, ``params``, ``telemetry``, ``steering``
    and ``pin``.
    """

    def __init__(
        self,
        url: str,
        system_id: int,
        origin,
        *,
        source_system: int | None = None,
        source_component: int = COMPANION_COMPONENT,
        signing_key: bytes | None = None,
        heartbeat_timeout_s: float = HEARTBEAT_TIMEOUT_S,
        full_attitude: bool = False,
    ):
        super().__init__(
            url, system_id, source_system=source_system, source_component=source_component, signing_key=signing_key
        )
        self.frame = origin if isinstance(origin, EnuFrame) else EnuFrame.from_origin(origin)
        self.heartbeat_timeout_s = heartbeat_timeout_s
        self.telemetry = Telemetry(self, self.frame)
        self.commands = Commands(self, self._source)
        self.params = Parameters(self)
        self._full_attitude = full_attitude
        self.use_profile(ArduPlaneProfile(full_attitude))  # until a heartbeat says which autopilot

    def use_profile(self, profile) -> None:
        """Speak ``profile``'s autopilot (:mod:`mission.link.autopilot`): its mode names, steering,
        speed/height commands and start sequence."""
        self.profile = profile
        self.telemetry.mode_names = profile.mode_names
        self.steering = profile.steering(self)

    @property
    def steer_mode(self) -> str:
        """The mode the agent steers in (GUIDED, OFFBOARD): leaving it is the pilot's override."""
        return self.profile.steer_mode

    # --- connection -----------------------------------------------------------------------
    def open(self, timeout_s: float = 10.0) -> MavlinkVehicleLink:
        super().open(timeout_s)
        return self

    def connect(self, timeout_s: float = 10.0) -> VehicleInfo:
        """Open the link and wait for the vehicle's heartbeat; check id, type and uniqueness."""
        self.open(timeout_s)
        deadline = time.monotonic() + timeout_s
        tm, pin = self.telemetry, self.pin
        # The duplicate check listens for one heartbeat period: between our vehicle's first two
        # heartbeats (1 Hz) every other autopilot with its id has sent one too. Telemetry alone
        # is not enough (it comes at 10-50 Hz; a second vehicle may send only heartbeats until
        # it hears us). A timeout with one heartbeat is accepted: check() keeps watching for a
        # duplicate for as long as the link runs.
        self.wait_for(
            lambda: tm.heartbeat is not None and (tm.heartbeats >= 2 or pin.claimants > 1),
            max(0.0, deadline - time.monotonic()),
        )
        with self._cond:
            heartbeat = tm.heartbeat
            others = sorted(pin.other_systems)
        if heartbeat is None:
            raise LinkTimeout(
                f"no heartbeat from system {self.system_id} on {self.url} within {timeout_s:g} s{self._heard(others)}"
            )
        if heartbeat.type != M.MAV_TYPE_FIXED_WING:
            raise WrongVehicle(
                f"system {self.system_id} on {self.url} is MAV_TYPE {heartbeat.type}, not a fixed-wing (1)"
            )
        if heartbeat.autopilot == M.MAV_AUTOPILOT_INVALID:
            raise WrongVehicle(f"system {self.system_id} on {self.url} is not an autopilot")
        self.check()
        if heartbeat.autopilot != getattr(self, "_profile_autopilot", None):
            self._profile_autopilot = heartbeat.autopilot
            self.use_profile(profile_for(heartbeat.autopilot, self._full_attitude))
        with self._cond:
            pin.connected = True
            address = pin.address
        return VehicleInfo(self.system_id, heartbeat.type, heartbeat.autopilot, address)

    def _heard(self, others: list[int]) -> str:
        """Why no heartbeat came, as far as the link can tell (the end of connect's message)."""
        channel = self._channel
        heard = f" (heard systems {others})" if others else " (heard nothing)"
        if channel is None:
            return heard
        bad = channel.counters.bad_signature
        if bad:
            heard = f" ({bad} frames failed the signature check: is the signing key right?)"
        hint = channel.diagnosis()  # serial: unplugged, or bytes but no frames (baud)
        if hint:
            heard = f" ({hint})"
        return heard

    @property
    def link_lost(self) -> bool:
        tm = self.telemetry
        return tm.heartbeat is not None and time.monotonic() - tm.heartbeat_wall > self.heartbeat_timeout_s

    @property
    def heartbeat_count(self) -> int:
        return self.telemetry.heartbeats

    @property
    def pinned_address(self) -> tuple | None:
        """The address the vehicle's frames are accepted from (None before the first one)."""
        return self.pin.pinned

    @property
    def ignored_sources(self) -> dict[tuple, int]:
        """Address -> frames ignored that claimed to be the vehicle (see :mod:`mission.link.pinning`)."""
        return self.pin.ignored_sources

    def check(self) -> None:
        """Raise ``LinkLost``, or while connecting ``DuplicateSystemId``, if the link is not trustworthy."""
        with self._cond:
            sources = self.pin.recent_sources()
            connected = self.pin.connected
        self.pin.require_unique(sources, connected, self.url)
        # A serial device unplugged (or just back) is waited for, not given up: the vehicle flies its
        # own failsafe meanwhile and the agent steers again when the heartbeats return.
        if self.link_lost and not (self._channel is not None and self._channel.recovering):
            raise LinkLost(
                f"system {self.system_id}: no heartbeat for "
                f"{time.monotonic() - self.telemetry.heartbeat_wall:.1f} s on {self.url}"
            )

    # --- commands (mission.link.commands) ---------------------------------------------------
    def set_mode(self, mode: str | int, timeout_s: float = 3.0) -> None:
        """Switch to a mode by the autopilot's name ("GUIDED", "OFFBOARD") and confirm by ACK."""
        self.profile.set_mode(self, mode, timeout_s)

    def arm(self, timeout_s: float = 3.0) -> None:
        self.commands.arm(timeout_s)

    def disarm(self, force: bool = False, timeout_s: float = 3.0) -> None:
        self.commands.disarm(force, timeout_s)

    def set_airspeed(self, speed_mps: float, timeout_s: float = 3.0) -> None:
        """ArduPilot: MAV_CMD_GUIDED_CHANGE_SPEED (43000), GUIDED only; PX4: the agent's own hold."""
        self.profile.set_airspeed(self, speed_mps, timeout_s)

    def send_airspeed(self, speed_mps: float, accel_mps2: float = 0.0) -> None:
        """MAV_CMD_GUIDED_CHANGE_SPEED (43000) as COMMAND_INT, not waiting for its ACK (in flight)."""
        self.commands.send_airspeed(speed_mps, accel_mps2)

    def set_altitude(self, altitude_m: float, timeout_s: float = 3.0) -> None:
        """ArduPilot: MAV_CMD_GUIDED_CHANGE_ALTITUDE (43001), relative to home, GUIDED only; PX4: the
        agent's own hold."""
        self.profile.set_altitude(self, altitude_m, timeout_s)

    def set_message_interval(self, msgid: int, rate_hz: float, timeout_s: float = 3.0) -> None:
        self.commands.set_message_interval(msgid, rate_hz, timeout_s)

    def reposition(
        self, east_m: float, north_m: float, altitude_m: float, radius_m: float, ccw: bool, timeout_s: float = 3.0
    ) -> None:
        """DO_REPOSITION (COMMAND_INT) to ``(east, north)`` of the scenario frame at ``altitude_m``
        above home, loitering there at ``radius_m`` (``ccw``): the autopilot's GUIDED target, which
        it flies to and circles by itself 3 s after the last setpoint (ArduPlane mode_guided.cpp)."""
        lat, lon, _ = self.frame.to_geodetic(east_m, north_m, altitude_m)
        self.commands.reposition(float(lat), float(lon), altitude_m, radius_m, ccw, timeout_s)

    @property
    def hand_over_mode(self) -> str | None:
        """The mode the agent's own hand-over leaves the vehicle in (None: it changes no mode)."""
        return self.profile.hand_over_mode

    def hand_over(
        self, east_m: float, north_m: float, altitude_m: float, radius_m: float, ccw: bool, timeout_s: float = 3.0
    ) -> None:
        """A long safe hold gives the aircraft to the autopilot, about its hold orbit's centre at
        its layer: ArduPilot nothing to send (its GUIDED timeout flies the GUIDED target), PX4 a
        DO_REPOSITION into Hold (:meth:`mission.link.px4.Px4Profile.hand_over`)."""
        self.profile.hand_over(self, east_m, north_m, altitude_m, radius_m, ccw, timeout_s)

    def take_back(self, timeout_s: float = 3.0) -> None:
        """Steering again after the agent's own hand-over: ArduPilot nothing (still GUIDED), PX4
        setpoints first, then OFFBOARD confirmed by heartbeat."""
        self.profile.take_back(self, timeout_s)

    def request_message(self, msgid: int, timeout_s: float = 3.0):
        """REQUEST_MESSAGE and return the message that follows the ACK."""
        return self.commands.request_message(msgid, timeout_s)

    def command_long(self, command: int, params=(), name: str | None = None, timeout_s: float = 3.0) -> int:
        return self.commands.command_long(command, params, name, timeout_s)

    def command_int(
        self,
        command: int,
        frame: int,
        params=(),
        x: int = 0,
        y: int = 0,
        z: float = 0.0,
        name: str | None = None,
        timeout_s: float = 3.0,
    ) -> int:
        return self.commands.command_int(command, frame, params, x, y, z, name, timeout_s)

    def prepare_guided(
        self,
        speed_mps: float,
        altitude_m: float,
        timeout_s: float = 3.0,
        *,
        stream_rates_hz: Mapping[int, float] | None = None,
        before_arm: Callable[[], T] | None = None,
    ) -> T | None:
        """The autopilot's start sequence: GUIDED (:func:`mission.link.guided.prepare_guided`) or
        OFFBOARD (:meth:`mission.link.px4.Px4Profile.take_control`)."""
        return self.profile.take_control(
            self, speed_mps, altitude_m, timeout_s, stream_rates_hz=stream_rates_hz, before_arm=before_arm
        )

    # --- parameters (mission.link.parameters) -----------------------------------------------
    def get_param(self, name: str, timeout_s: float = 3.0) -> float:
        return self.params.get(name, timeout_s)

    def set_param(self, name: str, value: float, timeout_s: float = 3.0) -> float:
        """PARAM_SET; returns the value the vehicle reports back (it may refuse and keep the old)."""
        return self.params.set(name, value, timeout_s)

    def list_params(self, timeout_s: float = 5.0) -> dict[str, float]:
        return self.params.list(timeout_s)

    def bank_limits_deg(self, timeout_s: float = 15.0) -> tuple[tuple[float, float], str] | None:
        """The vehicle's own bank limits ``((left, right) degrees, parameter names)``, or None
        (from the one parameter list; ``timeout_s`` for that list: a real ArduPlane has ~1000)."""
        return self.params.bank_limits_deg(timeout_s)

    def steering_owner(self, timeout_s: float = 1.0) -> int | None:
        """``sysid*256 + compid`` of who steers the vehicle, 0 for nobody, None if it cannot tell."""
        return self.params.steering_owner(timeout_s)

    # --- setpoints (mission.link.steering) --------------------------------------------------
    def send_bank(self, bank_rad: float) -> None:
        """SET_ATTITUDE_TARGET carrying ``bank_rad`` (+ right) as the roll of q."""
        self.steering.send_bank(bank_rad)

    def send_turn_rate(self, u_radps: float, speed_mps: float | None = None) -> None:
        """Turn-rate command (+ left) sent as the coordinated bank ``phi = -atan(u*V/g)``."""
        self.steering.send_turn_rate(u_radps, speed_mps)

    def send_yaw_rate(self, u_radps: float) -> None:
        """Body-rate form: attitude ignored, yaw rate = turn rate."""
        self.steering.send_yaw_rate(u_radps)

    def keep_alive(self, bank_rad: float, now_s: float) -> None:
        """Each tick the agent does not steer: PX4 a proof-of-life setpoint (at most 10 Hz, flown
        only in OFFBOARD) so that an operator can select OFFBOARD again; ArduPilot nothing."""
        self.profile.keep_alive(self, bank_rad, now_s)

    @property
    def setpoints_sent(self) -> int:
        return self.steering.sent

    # --- telemetry (mission.link.telemetry) -------------------------------------------------
    def state(self) -> VehicleState | None:
        self.take_in_pending()
        return self.telemetry.state

    def wait_state(self, newer_than_s: float | None = None, timeout_s: float = 1.0) -> VehicleState:
        """Block until a state stamped later than ``newer_than_s`` (vehicle time) arrives."""
        return self.telemetry.wait_state(newer_than_s, timeout_s)

    def wait_statustext(self, contains: str, timeout_s: float = 5.0) -> str:
        """Wait for a STATUSTEXT containing ``contains`` (seen since the link opened)."""
        return self.telemetry.wait_statustext(contains, timeout_s)

    def statustexts_since(self, count: int) -> tuple[list[str], int]:
        """STATUSTEXTs received after the first ``count`` (at most the last 100), and the new count."""
        return self.telemetry.statustexts_since(count)

    def wait_heartbeat(self, predicate: Callable[[Any], Any] = lambda hb: True, timeout_s: float = 3.0):
        """Wait for a heartbeat (newer than now) satisfying ``predicate``."""
        return self.telemetry.wait_heartbeat(predicate, timeout_s)

    @property
    def statustexts(self) -> collections.deque[str]:
        """The last 100 STATUSTEXTs."""
        return self.telemetry.statustexts

    @property
    def statustext_count(self) -> int:
        """STATUSTEXTs ever received."""
        return self.telemetry.statustext_count


if TYPE_CHECKING:

    def _satisfies_the_protocol(link: MavlinkVehicleLink) -> VehicleLink:
        return link  # mypy checks that MavlinkVehicleLink is a VehicleLink
