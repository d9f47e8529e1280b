"""The seam between an agent and its vehicle: ``VehicleLink`` and the typed ``VehicleState``.

The MAVLink implementation is :class:`mission.link.mavlink_link.MavlinkVehicleLink`; a test
double or another autopilot's link implements the same protocol (``tests/link/test_protocol.py``
holds the MAVLink one to it). A link may also offer ``inline()``, a context manager that has it
read on the caller's thread while the block runs (``AgentRunner.run`` flies inside it when the
link has one; it is optional, not in the protocol). Frames and signs (docs/reference/mavlink.md):
ENU metres about the scenario origin, ``gamma`` CCW from east, turn rate ``u`` + left, bank
``phi`` + right wing down.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol, TypeVar

T = TypeVar("T")


@dataclass(frozen=True)
class VehicleInfo:
    """Who answered ``connect``."""

    system_id: int
    vehicle_type: int  # MAV_TYPE
    autopilot: int  # MAV_AUTOPILOT
    address: str  # where its heartbeats come from


@dataclass(frozen=True)
class VehicleState:
    """One telemetry sample in the local frame, stamped with the vehicle's (simulated) time."""

    time_s: float  # vehicle time of the position fix (GLOBAL_POSITION_INT.time_boot_ms)
    position_enu_m: tuple[float, float, float]
    velocity_enu_mps: tuple[float, float, float]
    lat_deg: float
    lon_deg: float
    alt_m: float  # absolute (AMSL-ish), as the vehicle reports it
    gamma_rad: float  # heading, CCW from east (pi/2 - yaw)
    course_rad: float  # ground track, CCW from east
    bank_rad: float  # + right wing down
    turn_rate_radps: float  # u = d(gamma)/dt, + left
    airspeed_mps: float
    groundspeed_mps: float
    mode: str  # ArduPlane mode name, or "MODE_<n>" for one we do not know
    armed: bool
    heartbeat_seq: int = 0  # how many heartbeats the link had heard when mode/armed were taken

    @property
    def position_xy_m(self) -> tuple[float, float]:
        return self.position_enu_m[0], self.position_enu_m[1]


class VehicleLink(Protocol):
    """What an agent needs from its vehicle. Every command blocks until confirmed or raises
    (``LinkTimeout``, ``CommandRejected``, ``LinkLost``)."""

    system_id: int

    def connect(self, timeout_s: float = 10.0) -> VehicleInfo: ...

    def set_mode(self, mode: str, timeout_s: float = 3.0) -> None: ...

    def arm(self, timeout_s: float = 3.0) -> None: ...

    def set_airspeed(self, speed_mps: float, timeout_s: float = 3.0) -> None: ...

    def send_airspeed(self, speed_mps: float, accel_mps2: float = 0.0) -> None:
        """An airspeed setpoint in flight (GUIDED_CHANGE_SPEED), not waiting for its ACK."""

    def set_altitude(self, altitude_m: float, timeout_s: float = 3.0) -> None:
        """Hold ``altitude_m`` above the home / scenario origin."""

    def prepare_guided(
        self,
        speed_mps: float,
        altitude_m: float,
        timeout_s: float = 3.0,
        *,
        stream_rates_hz: Mapping[int, float] | None = None,
        before_arm: Callable[[], T] | None = None,
    ) -> T | None:
        """The start sequence: GUIDED, the telemetry rates (message id -> Hz), airspeed and
        altitude, ``before_arm()``, arm; returns what ``before_arm`` returned."""

    def bank_limits_deg(self, timeout_s: float = 15.0) -> tuple[tuple[float, float], str] | None:
        """The vehicle's own bank limits ``((left, right) degrees, where they were read)``, or None."""

    def reposition(
        self, east_m: float, north_m: float, altitude_m: float, radius_m: float, ccw: bool, timeout_s: float = 3.0
    ) -> None:
        """DO_REPOSITION: the vehicle's GUIDED target, its loiter radius and direction (ArduPilot)."""

    @property
    def hand_over_mode(self) -> str | None:
        """The mode the agent's own hand-over leaves the vehicle in (None: it changes no mode)."""

    def hand_over(
        self, east_m: float, north_m: float, altitude_m: float, radius_m: float, ccw: bool, timeout_s: float = 3.0
    ) -> None:
        """A long safe hold gives the aircraft to the autopilot about its hold orbit (per autopilot)."""

    def take_back(self, timeout_s: float = 3.0) -> None:
        """Steering again after the agent's own hand-over (per autopilot)."""

    def steering_owner(self, timeout_s: float = 1.0) -> int | None:
        """Who steers the vehicle (``sysid*256 + compid``, 0 nobody), None if it cannot tell."""

    def send_bank(self, bank_rad: float) -> None:
        """One bank setpoint (+ right). Call at the control rate; the vehicle loiters 3 s after the last."""

    def keep_alive(self, bank_rad: float, now_s: float) -> None:
        """Each tick the agent does not steer: what the autopilot needs to be given back (PX4: proof of life)."""

    def send_turn_rate(self, u_radps: float, speed_mps: float | None = None) -> None:
        """One setpoint as bank ``phi = -atan(u*V/g)`` (u + left)."""

    def state(self) -> VehicleState | None:
        """Latest telemetry, or None before the first position."""

    def wait_state(self, newer_than_s: float | None = None, timeout_s: float = 1.0) -> VehicleState: ...

    @property
    def heartbeat_count(self) -> int:
        """Heartbeats heard so far (compare with ``VehicleState.heartbeat_seq``)."""

    def statustexts_since(self, count: int) -> tuple[list[str], int]:
        """The vehicle's STATUSTEXTs received after the first ``count``, and the new count."""

    @property
    def counters(self) -> dict:
        """The link's frame counters (received, sent, dropped and why), for the flight log."""

    def check(self) -> None:
        """Raise ``LinkLost`` (no heartbeat for 3 s) or ``DuplicateSystemId`` if either happened."""

    def close(self) -> None: ...
