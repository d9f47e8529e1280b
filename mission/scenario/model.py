"""Validated, immutable scenario objects (docs/reference/scenario.md). Internal units: metres, seconds, radians."""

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
    graph: str  # "nearest" | "nearest-connected" | "fastest-certified" (mission.plan.design)
    sensing_range_m: float  # math.inf when unlimited
    rate_hz: float
    wind_mode: str = "ground"  # "ground" (course + ground-speed hold) | "air" (the paper's law on air data)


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
    """docs/reference/scenario.md#safety ``[safety]``, named as in the file. None = not set (the vehicle keeps its
    default).

    Metres above the origin for altitudes, metres around the origin for the radius, seconds for the
    timeout; they map onto ArduPlane's FENCE_* and FS_LONG_* parameters on the vehicle side.
    """

    fence_radius: float | None = None  # m around the ENU origin (FENCE_RADIUS)
    fence_alt_min: float | None = None  # m above the origin (FENCE_ALT_MIN)
    fence_alt_max: float | None = None  # m above the origin (FENCE_ALT_MAX)
    fence_action: str | None = None  # "rtl" | "report" (FENCE_ACTION 1 | 0)
    fs_long_timeout: float | None = None  # s of lost RC/GCS before fs_long_action (FS_LONG_TIMEOUT)
    fs_long_action: str | None = None  # "loiter" | "rtl" | "glide" (FS_LONG_ACTN 0 | 1 | 2)
    min_vertical_separation: float | None = None  # m between aircraft whose orbits share a radius band

    @property
    def has_fence(self) -> bool:
        return any(x is not None for x in (self.fence_radius, self.fence_alt_min, self.fence_alt_max))


TURBULENCE_LEVELS = ("none", "light", "moderate", "severe")


@dataclass(frozen=True)
class WindSettings:
    """``[wind]`` (docs/guides/wind.md): a steady wind, where it blows from, and seeded turbulence."""

    speed_mps: float
    from_deg: float  # clockwise from north, the direction it blows FROM (METAR, MAVLink WIND)
    design_speed_mps: float  # what `mission check` certifies against; the file's, else speed
    turbulence: str = "none"  # one of TURBULENCE_LEVELS (MIL-F-8785C / Dryden)
    seed: int = 1

    @property
    def velocity_enu(self) -> tuple[float, float]:
        """The air mass's velocity (m/s, east, north): it moves *towards* from_deg + 180."""
        rad = math.radians(self.from_deg)
        return (-self.speed_mps * math.sin(rad), -self.speed_mps * math.cos(rad))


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
    aircraft: str = "c172x"  # JSBSim airframe in the wheel's aircraft folder (docs/reference/scenario.md#vehicle)
    airspeed_range_mps: tuple[float, float] | None = None  # the hold's airspeed bounds; None: 0.7..1.3 x speed
    gains: tuple[float, float] | None = None  # followers: own (C1, C2); None: [guidance]'s pair
    autopilot: str = "arduplane"  # the autopilot `mission vehicle` emulates (docs/reference/px4.md)

    @property
    def airspeed_bounds(self) -> tuple[float, float]:
        """The airspeeds the ground-speed hold may command (m/s): the scenario's, else 0.7..1.3 x speed."""
        if self.airspeed_range_mps is not None:
            return self.airspeed_range_mps
        return (0.7 * self.speed_mps, 1.3 * self.speed_mps)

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
    wind: WindSettings | None = None  # None: still air, exactly today's behaviour

    @property
    def ids(self) -> tuple[int, ...]:
        return tuple(v.id for v in self.vehicles)

    def vehicle(self, vehicle_id: int) -> VehicleSpec:
        for v in self.vehicles:
            if v.id == vehicle_id:
                return v
        raise KeyError(vehicle_id)
