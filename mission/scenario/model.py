"""Validated, immutable scenario objects (SPEC §4). Internal units: metres, seconds, radians."""

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Origin:
    lat_deg: float
    lon_deg: float
    alt_m: float


@dataclass(frozen=True)
class World:
    target_m: tuple[float, float]  # ENU
    origin: Origin


@dataclass(frozen=True)
class GuidanceSettings:
    c1: float | None  # None: the stack picks certified gains (see mission.check.gains)
    c2: float | None
    graph: str  # "nearest" | "nearest-connected"
    sensing_range_m: float  # math.inf when unlimited
    rate_hz: float


@dataclass(frozen=True)
class SimSettings:
    duration_s: float
    dt_s: float


@dataclass(frozen=True)
class LeaderRule:
    """Proposition 1 constants for leaders that omit ``orbit_radius``."""

    beta: float
    alpha: float


@dataclass(frozen=True)
class SafetySettings:
    """SPEC §4/§11 ``[safety]``, named as in the file. None = not set (the vehicle keeps its default).

    Metres above the origin for altitudes, metres around the origin for the radius, seconds for the
    timeout; they map onto ArduPlane's FENCE_* and FS_LONG_* parameters on the vehicle side.
    """

    fence_radius: float | None = None  # m around the ENU origin (FENCE_RADIUS)
    fence_alt_min: float | None = None  # m above the origin (FENCE_ALT_MIN)
    fence_alt_max: float | None = None  # m above the origin (FENCE_ALT_MAX)
    fence_action: str | None = None  # "rtl" | "report" (FENCE_ACTION 1 | 0)
    fs_long_timeout: float | None = None  # s without setpoints before fs_long_action (FS_LONG_TIMEOUT)
    fs_long_action: str | None = None  # "loiter" | "rtl" | "glide" (FS_LONG_ACTN 0 | 1 | 2)
    min_vertical_separation: float | None = None  # m between aircraft whose orbits share a radius band

    @property
    def has_fence(self) -> bool:
        return any(x is not None for x in (self.fence_radius, self.fence_alt_min, self.fence_alt_max))


@dataclass(frozen=True)
class VehicleSpec:
    id: int  # 1..250, also the MAVLink system id
    role: str  # "leader" | "follower"
    position_m: tuple[float, float]  # ENU at t = 0
    gamma_rad: float  # heading, CCW from east
    speed_mps: float
    turn_rate_limits: tuple[float, float]  # (u_min < 0, u_max > 0) rad/s, + = left
    bank_limits_deg: tuple[float, float]  # (left, right), both positive; derived if not given
    altitude_m: float  # above the origin
    orbit_radius_m: float | None = None  # leaders only; None -> Proposition 1
    orbit_direction: str = "auto"  # "ccw" | "cw" | "auto"
    senses: tuple[int, ...] | None = None  # explicit sensing list
    out_neighbour: int | None = None  # fixed communication edge
    aircraft: str = "c172x"  # JSBSim airframe in the wheel's aircraft folder (SPEC §4, §8)
    autopilot: str = "arduplane"  # the autopilot `mission vehicle` emulates (docs/reference/px4.md)

    @property
    def is_leader(self) -> bool:
        return self.role == "leader"

    @property
    def course_deg(self) -> float:
        """Heading as a MAVLink course: degrees clockwise from north, [0, 360)."""
        return math.degrees(math.pi / 2 - self.gamma_rad) % 360.0


@dataclass(frozen=True)
class Scenario:
    name: str
    source: str  # file path (or "<built-in>") for messages
    world: World
    guidance: GuidanceSettings
    sim: SimSettings
    leaders: LeaderRule | None
    vehicles: tuple[VehicleSpec, ...]  # in file order
    safety: SafetySettings = SafetySettings()  # all None when the file has no [safety]

    @property
    def ids(self) -> tuple[int, ...]:
        return tuple(v.id for v in self.vehicles)

    def vehicle(self, vehicle_id: int) -> VehicleSpec:
        for v in self.vehicles:
            if v.id == vehicle_id:
                return v
        raise KeyError(vehicle_id)
