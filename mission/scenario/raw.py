"""The scenario file's shape as msgspec Structs: types and unknown keys are checked here.

Cross-field rules (limits signs, roles, ids) live in ``loader.py``; this file is only the schema.
"""

from typing import Literal

import msgspec


class _Strict(msgspec.Struct, forbid_unknown_fields=True, kw_only=True):
    pass


class RawOrigin(_Strict, kw_only=True):
    lat: float
    lon: float
    alt: float = 0.0


class RawWorld(_Strict, kw_only=True):
    target: tuple[float, float]
    origin: RawOrigin


class RawGuidance(_Strict, kw_only=True):
    c1: float | None = None
    c2: float | None = None
    graph: Literal["nearest", "nearest-connected", "fastest-certified"] = "nearest-connected"
    sensing_range: float | None = None
    rate_hz: float = 20.0
    wind_mode: Literal["ground", "air"] = "ground"  # docs/guides/wind.md


class RawSim(_Strict, kw_only=True):
    duration: float = 120.0
    dt: float = 0.01


class RawLeaders(_Strict, kw_only=True):
    beta: float = 1.0
    alpha: float = 0.6667


class RawVehicle(_Strict, kw_only=True):
    id: int
    role: Literal["leader", "follower"]
    position: tuple[float, float]
    gamma: float | None = None
    course_deg: float | None = None
    speed: float
    turn_rate_limits: tuple[float, float] | None = None
    bank_limits_deg: tuple[float, float] | None = None
    orbit_radius: float | None = None
    orbit_direction: Literal["ccw", "cw", "auto"] | None = None
    altitude: float = 100.0
    senses: list[int] | None = None
    out_neighbour: int | None = None
    aircraft: str = "c172x"  # JSBSim airframe (docs/guides/jsbsim.md); the mock backend ignores it
    airspeed_range: tuple[float, float] | None = None  # m/s the ground-speed hold may command
    gains: tuple[float, float] | None = None  # followers: (C1, C2) replacing [guidance]'s pair
    autopilot: Literal["arduplane", "px4"] = "arduplane"  # the autopilot the vehicle emulates


class RawSafety(_Strict, kw_only=True):
    """docs/reference/scenario.md#safety ``[safety]``: every key optional; None means "not set" (the vehicle's
    default)."""

    fence_radius: float | None = None
    fence_alt_min: float | None = None
    fence_alt_max: float | None = None
    fence_action: Literal["rtl", "report"] | None = None
    fs_long_timeout: float | None = None
    fs_long_action: Literal["loiter", "rtl", "glide"] | None = None
    min_vertical_separation: float | None = None


class RawWind(_Strict, kw_only=True):
    """``[wind]`` (docs/guides/wind.md): a steady wind plus optional seeded turbulence."""

    speed: float
    from_deg: float = 0.0
    design_speed: float | None = None
    turbulence: Literal["none", "light", "moderate", "severe"] = "none"
    seed: int = 1


VEHICLE_KEYS = frozenset(RawVehicle.__struct_fields__)
TOP_LEVEL_KEYS = frozenset(
    {"schema", "name", "world", "guidance", "sim", "leaders", "defaults", "vehicle", "safety", "wind"}
)

# Every key the loader accepts, per table ("" is the top level; "world.origin" the inline table),
# as the structs above declare them: docs/reference/scenario.md is checked against this.
SECTION_KEYS: dict[str, frozenset[str]] = {
    "": TOP_LEVEL_KEYS,
    "world": frozenset(RawWorld.__struct_fields__),
    "world.origin": frozenset(RawOrigin.__struct_fields__),
    "guidance": frozenset(RawGuidance.__struct_fields__),
    "sim": frozenset(RawSim.__struct_fields__),
    "leaders": frozenset(RawLeaders.__struct_fields__),
    "safety": frozenset(RawSafety.__struct_fields__),
    "wind": frozenset(RawWind.__struct_fields__),
    "defaults": VEHICLE_KEYS - {"id"},
    "vehicle": VEHICLE_KEYS,
}
