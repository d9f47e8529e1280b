"""The seam between the vehicle-side MAVLink endpoint and a physics backend (mock or JSBSim).

The endpoint owns MAVLink, modes, timeouts and clocks; a backend owns only the aircraft's
physics and its inner loops. Units: SI, radians. Frames: geodetic position, NED velocity,
MAVLink attitude (roll + right wing down, yaw clockwise from north).
"""

from dataclasses import dataclass
from typing import Protocol

import msgspec


@dataclass(frozen=True)
class InitialState:
    """Where and how a backend starts (from the scenario)."""

    lat_deg: float
    lon_deg: float
    alt_m: float  # above the scenario origin's ellipsoid height, i.e. absolute altitude (AMSL-ish)
    origin_alt_m: float  # the scenario origin's altitude: relative altitude = alt_m - origin_alt_m
    yaw_rad: float  # clockwise from north
    airspeed_mps: float
    bank_left_limit_rad: float  # physical limits, both positive
    bank_right_limit_rad: float
    wind_ne_mps: tuple[float, float] = (0.0, 0.0)  # steady wind (north, east) the air mass moves with
    turbulence: str = "none"  # Dryden level (vehicles.turbulence): "none" | "light" | "moderate" | "severe"
    turbulence_seed: int = 1  # with the vehicle id, picks this aircraft's gust stream
    vehicle_id: int = 0


class BackendState(msgspec.Struct, frozen=True, gc=False):
    """What the endpoint needs to fill the docs/reference/mavlink.md telemetry messages.

    A frozen msgspec Struct rather than a frozen dataclass: the endpoint takes one after every
    physics step (20 Hz per vehicle) and the dataclass's 17 ``object.__setattr__`` calls cost
    ~10x more, which on the JSBSim backend was ~2 % of the physics."""

    time_s: float  # simulated time since start
    lat_deg: float
    lon_deg: float
    alt_m: float  # absolute
    roll_rad: float
    pitch_rad: float
    yaw_rad: float  # clockwise from north, (-pi, pi]
    rollspeed_radps: float
    pitchspeed_radps: float
    yawspeed_radps: float
    airspeed_mps: float
    groundspeed_mps: float
    vn_mps: float
    ve_mps: float
    vd_mps: float
    climb_mps: float
    throttle_pct: float


class PhysicsBackend(Protocol):
    """A simulated airframe with its own inner loops. All commands are held until replaced."""

    def state(self) -> BackendState: ...

    def step(self, dt_s: float) -> None:
        """Advance simulated time by ``dt_s`` seconds."""

    def command_bank(self, roll_rad: float) -> None:
        """Hold this bank (MAVLink sign), clipped by the backend to its physical limits."""

    def command_turn_rate(self, yaw_rate_radps: float) -> None:
        """Hold this coordinated turn rate (MAVLink sign: + clockwise), within the bank limits."""

    def command_airspeed(self, airspeed_mps: float) -> None: ...

    def command_altitude(self, alt_m: float) -> None:
        """Hold this absolute altitude."""

    def physical_bank_limits(self) -> tuple[float, float]:
        """``(left, right)`` bank limits of the airframe itself (rad, both positive): damage and
        structure, fixed for the flight. No parameter may widen them."""

    def set_bank_limits(self, left_rad: float, right_rad: float) -> None:
        """Fly within these bank limits (rad, both positive; e.g. from a ROLL_LIM_ PARAM_SET).
        The endpoint's parameter table never lets them exceed ``physical_bank_limits()``."""
