"""Load and validate a scenario file (SPEC §4). Every refusal names the file, vehicle and key.

Nothing downstream ever sees a half-valid scenario: either a complete ``Scenario`` comes back
or a ``ScenarioError`` with one line a user can act on.
"""

import math
import re
import tomllib
from pathlib import Path
from typing import Any

import msgspec

from mission.errors import ScenarioError
from mission.scenario.model import (
    GuidanceSettings,
    LeaderRule,
    Origin,
    SafetySettings,
    Scenario,
    SimSettings,
    VehicleSpec,
    World,
)
from mission.scenario.raw import (
    TOP_LEVEL_KEYS,
    VEHICLE_KEYS,
    RawGuidance,
    RawLeaders,
    RawSafety,
    RawSim,
    RawVehicle,
    RawWorld,
)
from vehicles.limits import bank_limits_from_turn_rate, turn_rate_limits_from_bank, wrap

SCHEMA_VERSION = 1
MAX_VEHICLE_ID = 250  # MAVLink system ids 251..255 are conventionally ground stations
LEADER_ONLY_KEYS = ("orbit_radius", "orbit_direction")
_HEADING_KEYS = ("gamma", "course_deg")
_LIMIT_KEYS = ("turn_rate_limits", "bank_limits_deg")


def load_scenario(path: str | Path) -> Scenario:
    """Read, validate and return the scenario at ``path``; raise ScenarioError on any problem."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such scenario file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot read scenario file: {exc}") from None
    return scenario_from_toml(text, source=str(path), default_name=path.stem)


def scenario_from_toml(text: str, source: str, default_name: str = "scenario") -> Scenario:
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {exc}") from None
    return scenario_from_dict(raw, source=source, default_name=default_name)


def scenario_from_dict(raw: dict[str, Any], source: str, default_name: str = "scenario") -> Scenario:
    """Validate an already-parsed scenario mapping (as TOML gives it)."""
    where = _Where(source)
    _refuse_non_finite(raw, where)
    unknown = sorted(set(raw) - TOP_LEVEL_KEYS)
    if unknown:
        raise where.error(f"unknown top-level key {unknown[0]!r} (allowed: {', '.join(sorted(TOP_LEVEL_KEYS))})")
    if "schema" not in raw:
        raise where.error("missing key 'schema' (this version reads schema = 1)")
    if raw["schema"] != SCHEMA_VERSION or isinstance(raw["schema"], bool):
        raise where.error(f"key 'schema': unsupported schema {raw['schema']!r} (this version reads schema = 1)")
    name = raw.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise where.error("key 'name': expected a non-empty string")

    if "world" not in raw:
        raise where.error("missing section [world] (needs target and origin)")
    world_raw = _convert(raw["world"], RawWorld, where, "[world]")
    guidance_raw = _convert(raw.get("guidance", {}), RawGuidance, where, "[guidance]")
    sim_raw = _convert(raw.get("sim", {}), RawSim, where, "[sim]")
    leaders_raw = _convert(raw["leaders"], RawLeaders, where, "[leaders]") if "leaders" in raw else None
    safety = _safety(_convert(raw.get("safety", {}), RawSafety, where, "[safety]"), where)

    defaults = raw.get("defaults", {})
    if not isinstance(defaults, dict):
        raise where.error("[defaults] must be a table")
    bad = sorted(set(defaults) - VEHICLE_KEYS) or (["id"] if "id" in defaults else [])
    if bad:
        raise where.error(f"[defaults]: key {bad[0]!r} cannot be a default (allowed: any [[vehicle]] key but id)")

    vehicle_tables = raw.get("vehicle", [])
    if not isinstance(vehicle_tables, list) or not vehicle_tables:
        raise where.error("no [[vehicle]] tables: a scenario needs at least one leader")
    vehicles = tuple(_vehicle(t, defaults, k, where) for k, t in enumerate(vehicle_tables))

    world = World(
        target_m=world_raw.target,
        origin=Origin(lat_deg=world_raw.origin.lat, lon_deg=world_raw.origin.lon, alt_m=world_raw.origin.alt),
    )
    if not (-90.0 <= world.origin.lat_deg <= 90.0 and -180.0 <= world.origin.lon_deg <= 180.0):
        raise where.error("[world] key 'origin': lat must be in [-90, 90] and lon in [-180, 180]")
    guidance = _guidance(guidance_raw, where)
    if sim_raw.duration <= 0 or sim_raw.dt <= 0 or sim_raw.dt > sim_raw.duration:
        raise where.error("[sim]: need duration > 0 and 0 < dt <= duration")
    if leaders_raw is not None and leaders_raw.beta <= 0:
        raise where.error("[leaders] key 'beta': must be > 0 (Proposition 1)")
    leaders = LeaderRule(beta=leaders_raw.beta, alpha=leaders_raw.alpha) if leaders_raw else None

    _check_cross_vehicle(vehicles, leaders, where)
    return Scenario(
        name=name,
        source=source,
        world=world,
        guidance=guidance,
        sim=SimSettings(duration_s=sim_raw.duration, dt_s=sim_raw.dt),
        leaders=leaders,
        vehicles=vehicles,
        safety=safety,
    )


class _Where:
    """Builds error messages that start with the file (and vehicle) they are about."""

    def __init__(self, source: str, vehicle: str | None = None):
        self.source = source
        self.vehicle = vehicle

    def at_vehicle(self, label: str) -> "_Where":
        return _Where(self.source, label)

    def error(self, message: str) -> ScenarioError:
        prefix = f"{self.source}: {self.vehicle}: " if self.vehicle else f"{self.source}: "
        return ScenarioError(prefix + message)


_MSGSPEC_PATH = re.compile(r"^(?P<msg>.*?)(?: - at `\$(?P<path>[^`]*)`)?$")


def _convert(obj: Any, struct: type, where: _Where, section: str):
    """msgspec conversion with its error rewritten as 'section key 'x': problem'."""
    if not isinstance(obj, dict):
        raise where.error(f"{section} must be a table")
    try:
        return msgspec.convert(obj, struct)
    except msgspec.ValidationError as exc:
        match = _MSGSPEC_PATH.match(str(exc))
        msg, path = match.group("msg"), (match.group("path") or "")
        unknown = re.match(r"Object contains unknown field `(.+)`", msg)
        missing = re.match(r"Object missing required field `(.+)`", msg)
        lead = f"{section}: " if section else ""
        if unknown:
            allowed = ", ".join(struct.__struct_fields__)
            raise where.error(f"{lead}unknown key {unknown.group(1)!r} (allowed: {allowed})") from None
        if missing:
            raise where.error(f"{lead}missing key {missing.group(1)!r}") from None
        key = path.lstrip(".").split(".")[0].split("[")[0] if path else "?"
        lead = f"{section} " if section else ""
        raise where.error(f"{lead}key {key!r}: {msg[0].lower() + msg[1:]}") from None


def _refuse_non_finite(obj: Any, where: _Where, path: str = "") -> None:
    if isinstance(obj, float) and not math.isfinite(obj):
        label = path
        vm = re.match(r"vehicle\[(\d+)\]\.?(.*)", path)
        if vm:
            raise where.error(f"vehicle #{int(vm.group(1)) + 1}: key {vm.group(2)!r}: non-finite number {obj}")
        raise where.error(f"key {label!r}: non-finite number {obj}")
    if isinstance(obj, dict):
        for k, v in obj.items():
            _refuse_non_finite(v, where, f"{path}.{k}" if path else str(k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            _refuse_non_finite(v, where, f"{path}[{i}]")


def _vehicle(table: Any, defaults: dict, index: int, where: _Where) -> VehicleSpec:
    if not isinstance(table, dict):
        raise where.error(f"[[vehicle]] #{index + 1} must be a table")
    vid = table.get("id")
    label = f"vehicle {vid}" if isinstance(vid, int) and not isinstance(vid, bool) else f"vehicle #{index + 1}"
    vw = where.at_vehicle(label)
    if "gamma" in table and "course_deg" in table:
        raise vw.error("keys 'gamma' and 'course_deg' both given: give one heading")
    if "turn_rate_limits" in table and "bank_limits_deg" in table:
        raise vw.error("keys 'turn_rate_limits' and 'bank_limits_deg' both given: give one kind of limit")

    merged = dict(table)
    is_follower = table.get("role") == "follower"
    for key, value in defaults.items():
        if key in merged:
            continue
        if key in _HEADING_KEYS and any(k in table for k in _HEADING_KEYS):
            continue  # the vehicle's own heading wins over a default of the other kind
        if key in _LIMIT_KEYS and any(k in table for k in _LIMIT_KEYS):
            continue
        if key in LEADER_ONLY_KEYS and is_follower:
            continue
        merged[key] = value
    if "gamma" in merged and "course_deg" in merged:
        raise vw.error("keys 'gamma' and 'course_deg' both given (one through [defaults]): give one heading")

    rv: RawVehicle = _convert(merged, RawVehicle, vw, "")
    if isinstance(rv.id, bool) or not 1 <= rv.id <= MAX_VEHICLE_ID:
        raise vw.error(f"key 'id': must be an integer 1..{MAX_VEHICLE_ID} (it is also the MAVLink system id)")
    if rv.gamma is None and rv.course_deg is None:
        raise vw.error("missing heading: give 'gamma' (rad, CCW from east) or 'course_deg' (clockwise from north)")
    gamma = rv.gamma if rv.gamma is not None else math.pi / 2 - math.radians(rv.course_deg)
    if rv.speed <= 0:
        raise vw.error(f"key 'speed': must be > 0 m/s, got {rv.speed}")

    if rv.turn_rate_limits is not None:
        lower, upper = rv.turn_rate_limits
        if lower >= 0 or upper <= 0:
            raise vw.error(f"key 'turn_rate_limits': need lower < 0 < upper (rad/s, + = left), got [{lower}, {upper}]")
        left, right = bank_limits_from_turn_rate(lower, upper, rv.speed)
        limits = (float(lower), float(upper))
        bank = (float(left), float(right))
    elif rv.bank_limits_deg is not None:
        left, right = rv.bank_limits_deg
        if not (0 < left < 90 and 0 < right < 90):
            raise vw.error(f"key 'bank_limits_deg': need 0 < left, right < 90 degrees, got [{left}, {right}]")
        u_min, u_max = turn_rate_limits_from_bank(left, right, rv.speed)
        limits = (float(u_min), float(u_max))
        bank = (float(left), float(right))
    else:
        raise vw.error("missing limits: give 'turn_rate_limits' or 'bank_limits_deg' (here or in [defaults])")

    if rv.role == "follower":
        for key in LEADER_ONLY_KEYS:
            if key in table:
                raise vw.error(f"key {key!r}: only leaders have an orbit (followers take theirs from the graph)")
    if rv.role == "leader" and rv.out_neighbour is not None:
        raise vw.error("key 'out_neighbour': leaders are sinks of the communication graph")
    if rv.orbit_radius is not None and rv.orbit_radius <= 0:
        raise vw.error(f"key 'orbit_radius': must be > 0 m, got {rv.orbit_radius}")
    if rv.senses is not None and rv.id in rv.senses:
        raise vw.error("key 'senses': a vehicle cannot list itself")
    if rv.out_neighbour is not None and rv.out_neighbour == rv.id:
        raise vw.error("key 'out_neighbour': a vehicle cannot be its own out-neighbour")
    if not re.fullmatch(r"[A-Za-z0-9][\w.-]*", rv.aircraft):
        # Whether the JSBSim backend can fly it is checked where JSBSim is (sim_bridge.airframes).
        raise vw.error(f"key 'aircraft': expected a JSBSim aircraft folder name such as 'c172x', got {rv.aircraft!r}")

    return VehicleSpec(
        id=rv.id,
        role=rv.role,
        position_m=(float(rv.position[0]), float(rv.position[1])),
        gamma_rad=float(wrap(gamma)),
        speed_mps=float(rv.speed),
        turn_rate_limits=limits,
        bank_limits_deg=bank,
        altitude_m=float(rv.altitude),
        orbit_radius_m=None if rv.orbit_radius is None else float(rv.orbit_radius),
        orbit_direction=(rv.orbit_direction or "auto") if rv.role == "leader" else "auto",
        senses=None if rv.senses is None else tuple(rv.senses),
        out_neighbour=rv.out_neighbour,
        aircraft=rv.aircraft,
        autopilot=rv.autopilot,
    )


def _guidance(g: RawGuidance, where: _Where) -> GuidanceSettings:
    if (g.c1 is None) != (g.c2 is None):
        raise where.error("[guidance]: give both 'c1' and 'c2', or neither (then certified gains are chosen)")
    if g.c1 is not None and g.c1 <= 0:
        raise where.error(f"[guidance] key 'c1': must be > 0, got {g.c1}")
    if g.c2 is not None and g.c2 < 0:
        raise where.error(f"[guidance] key 'c2': must be >= 0, got {g.c2}")
    if g.rate_hz <= 0:
        raise where.error(f"[guidance] key 'rate_hz': must be > 0, got {g.rate_hz}")
    if g.sensing_range is not None and g.sensing_range <= 0:
        raise where.error(f"[guidance] key 'sensing_range': must be > 0 m, got {g.sensing_range}")
    return GuidanceSettings(
        c1=g.c1,
        c2=g.c2,
        graph=g.graph,
        sensing_range_m=math.inf if g.sensing_range is None else float(g.sensing_range),
        rate_hz=float(g.rate_hz),
    )


# ArduPlane's documented ranges for the parameters these keys become (AC_Fence, Plane parameters),
# so a scenario that loads is one every vehicle accepts.
SAFETY_RANGES = {
    "fence_radius": (30.0, 10000.0, "m"),
    "fence_alt_min": (-100.0, 100.0, "m"),
    "fence_alt_max": (10.0, 1000.0, "m"),
    "fs_long_timeout": (1.0, 300.0, "s"),
    "min_vertical_separation": (0.0, 1000.0, "m"),
}


def _safety(s: RawSafety, where: _Where) -> SafetySettings:
    for key, (lo, hi, unit) in SAFETY_RANGES.items():
        value = getattr(s, key)
        if value is not None and not lo <= value <= hi:
            raise where.error(f"[safety] key {key!r}: must be in [{lo:g}, {hi:g}] {unit}, got {value}")
    if s.fence_alt_min is not None and s.fence_alt_max is not None and s.fence_alt_min >= s.fence_alt_max:
        raise where.error(
            f"[safety] keys 'fence_alt_min' and 'fence_alt_max': need min < max, got {s.fence_alt_min} >= {s.fence_alt_max}"
        )
    return SafetySettings(
        **{k: (float(v) if isinstance(v, int | float) else v) for k, v in msgspec.structs.asdict(s).items()}
    )


def _check_cross_vehicle(vehicles: tuple[VehicleSpec, ...], leaders: LeaderRule | None, where: _Where) -> None:
    seen: set[int] = set()
    for v in vehicles:
        if v.id in seen:
            raise where.at_vehicle(f"vehicle {v.id}").error("key 'id': duplicate id (ids are MAVLink system ids)")
        seen.add(v.id)
    if not any(v.is_leader for v in vehicles):
        raise where.error('no leader: at least one [[vehicle]] needs role = "leader"')
    for v in vehicles:
        vw = where.at_vehicle(f"vehicle {v.id}")
        for other in v.senses or ():
            if other not in seen:
                raise vw.error(f"key 'senses': no vehicle with id {other}")
        if v.out_neighbour is not None and v.out_neighbour not in seen:
            raise vw.error(f"key 'out_neighbour': no vehicle with id {v.out_neighbour}")
        if v.is_leader and v.orbit_radius_m is None and leaders is None:
            raise vw.error("no 'orbit_radius' and no [leaders] section for Proposition 1: give one")
