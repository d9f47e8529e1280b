"""Load and validate a scenario file (docs/reference/scenario.md). Every refusal names the file,
vehicle and key.

Nothing downstream ever sees a half-valid scenario: either a complete ``Scenario`` comes back
or a ``ScenarioError`` with one line per problem a user can act on (up to ``MAX_REPORTED``). Each
section and each vehicle is validated on its own, so one mistake does not hide the next: a step
that fails adds its line to ``Problems`` and the steps that do not depend on it still run.
"""

import math
import re
import tomllib
from pathlib import Path
from typing import Any

import msgspec

from mission.errors import ScenarioError
from mission.scenario.bounds import limits_depend_on_bad, out_of_bounds, steps_problem, turn_rate_problem
from mission.scenario.model import (
    GuidanceSettings,
    LeaderRule,
    Origin,
    SafetySettings,
    Scenario,
    SimSettings,
    VehicleSpec,
    WindSettings,
    World,
)
from mission.scenario.problems import Problems, Where, convert
from mission.scenario.raw import (
    TOP_LEVEL_KEYS,
    VEHICLE_KEYS,
    RawGuidance,
    RawLeaders,
    RawSafety,
    RawSim,
    RawVehicle,
    RawWind,
    RawWorld,
)
from vehicles.limits import bank_limits_from_turn_rate, turn_rate_limits_from_bank, wrap

SCHEMA_VERSION = 1
MAX_VEHICLE_ID = 250  # MAVLink system ids 251..255 are conventionally ground stations
LEADER_ONLY_KEYS = ("orbit_radius", "orbit_direction")
FOLLOWER_ONLY_KEYS = ("gains",)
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
    where = Where(source)
    problems = Problems(source)
    _refuse_non_finite(raw, raw, where, problems)
    for key in sorted(set(raw) - TOP_LEVEL_KEYS):
        problems.add(where.error(f"unknown top-level key {key!r} (allowed: {', '.join(sorted(TOP_LEVEL_KEYS))})"))
    if "schema" not in raw:
        problems.add(where.error("missing key 'schema' (this version reads schema = 1)"))
    elif raw["schema"] != SCHEMA_VERSION or isinstance(raw["schema"], bool):
        # Another schema's keys mean other things: listing them as errors would only mislead.
        raise where.error(f"key 'schema': unsupported schema {raw['schema']!r} (this version reads schema = 1)")
    name = raw.get("name", default_name)
    if not isinstance(name, str) or not name:
        problems.add(where.error("key 'name': expected a non-empty string"))

    if "world" not in raw:
        problems.add(where.error("missing section [world] (needs target and origin)"))
        world = None
    else:
        world = problems.attempt(_world, raw["world"], where)
    guidance = problems.attempt(_guidance, raw.get("guidance", {}), where)
    sim = problems.attempt(_sim, raw.get("sim", {}), where)
    leaders = problems.attempt(_leaders, raw["leaders"], where) if "leaders" in raw else None
    safety = problems.attempt(_safety, raw.get("safety", {}), where)
    wind = problems.attempt(_wind, raw["wind"], where) if "wind" in raw else None
    defaults = problems.attempt(_defaults, raw.get("defaults", {}), where)

    vehicle_tables = raw.get("vehicle", [])
    if not isinstance(vehicle_tables, list) or not vehicle_tables:
        problems.add(where.error("no [[vehicle]] tables: a scenario needs at least one leader"))
        vehicle_tables = []
    loaded = [problems.attempt(_vehicle, t, defaults or {}, k, where) for k, t in enumerate(vehicle_tables)]
    vehicles = tuple(v for v in loaded if v is not None)
    if vehicle_tables:
        _check_cross_vehicle(vehicles, len(loaded) == len(vehicles), "leaders" in raw, where, problems)

    problems.raise_if_any()
    return Scenario(
        name=name,
        source=source,
        world=world,
        guidance=guidance,
        sim=sim,
        leaders=leaders,
        vehicles=vehicles,
        safety=safety,
        wind=wind,
    )


def _world(table: Any, where: "Where") -> World:
    raw = convert(table, RawWorld, where, "[world]")
    if not (-90.0 <= raw.origin.lat <= 90.0 and -180.0 <= raw.origin.lon <= 180.0):
        raise where.error("[world] key 'origin': lat must be in [-90, 90] and lon in [-180, 180]")
    _refuse_out_of_bounds(where, "[world]", "world", raw)
    _refuse_out_of_bounds(where, "[world] origin", "world.origin", raw.origin)
    return World(
        target_m=raw.target, origin=Origin(lat_deg=raw.origin.lat, lon_deg=raw.origin.lon, alt_m=raw.origin.alt)
    )


def _sim(table: Any, where: "Where") -> SimSettings:
    raw = convert(table, RawSim, where, "[sim]")
    if raw.duration <= 0 or raw.dt <= 0 or raw.dt > raw.duration:
        raise where.error("[sim]: need duration > 0 and 0 < dt <= duration")
    _refuse_out_of_bounds(where, "[sim]", "sim", raw)
    if problem := steps_problem(raw.duration, raw.dt):
        raise where.error(f"[sim] keys 'duration' and 'dt': {problem}")
    return SimSettings(duration_s=raw.duration, dt_s=raw.dt)


def _leaders(table: Any, where: "Where") -> LeaderRule:
    raw = convert(table, RawLeaders, where, "[leaders]")
    if raw.beta <= 0:
        raise where.error("[leaders] key 'beta': must be > 0 (Proposition 1)")
    _refuse_out_of_bounds(where, "[leaders]", "leaders", raw)
    return LeaderRule(beta=raw.beta, alpha=raw.alpha)


def _defaults(table: Any, where: "Where") -> dict:
    if not isinstance(table, dict):
        raise where.error("[defaults] must be a table")
    bad = sorted(set(table) - VEHICLE_KEYS) or (["id"] if "id" in table else [])
    if bad:
        raise where.error(f"[defaults]: key {bad[0]!r} cannot be a default (allowed: any [[vehicle]] key but id)")
    return table


def _refuse_non_finite(obj: Any, raw: dict, where: Where, problems: Problems, path: str = "") -> None:
    """One line per non-finite number anywhere in the file; a vehicle's is named by its id."""
    if isinstance(obj, float) and not math.isfinite(obj):
        vm = re.match(r"vehicle\[(\d+)\]\.?(.*)", path)
        if vm:
            label = _vehicle_label(raw["vehicle"][int(vm.group(1))], int(vm.group(1)))
            key = re.split(r"[.\[]", vm.group(2))[0]
            problems.add_non_finite(where.at_vehicle(label).error(f"key {key!r}"), obj)
        else:
            head, _, rest = path.partition(".")
            key = re.split(r"[.\[]", rest)[0]
            in_section = rest and isinstance(raw.get(head), dict)
            problems.add_non_finite(
                where.error(f"[{head}] key {key!r}" if in_section else f"key {head.split('[')[0]!r}"), obj
            )
    if isinstance(obj, dict):
        for k, v in obj.items():
            _refuse_non_finite(v, raw, where, problems, f"{path}.{k}" if path else str(k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            _refuse_non_finite(v, raw, where, problems, f"{path}[{i}]")


def _refuse_out_of_bounds(where: Where, label: str, section: str, struct) -> None:
    """One line per number of a converted table outside its physical bounds (mission.scenario.bounds)."""
    found = out_of_bounds(section, msgspec.structs.asdict(struct))
    if found:
        raise ScenarioError("\n".join(str(where.error(f"{label} {line}")) for line in found.values()))


def _vehicle_label(table: Any, index: int) -> str:
    """ "vehicle 3" by its id, or "[[vehicle]] #2" (its place in the file) when it has no usable id."""
    vid = table.get("id") if isinstance(table, dict) else None
    return f"vehicle {vid}" if isinstance(vid, int) and not isinstance(vid, bool) else f"[[vehicle]] #{index + 1}"


def _vehicle(table: Any, defaults: dict, index: int, where: Where) -> VehicleSpec:
    """One [[vehicle]] with its defaults: every rule it breaks, one line each."""
    if not isinstance(table, dict):
        raise where.error(f"[[vehicle]] #{index + 1} must be a table")
    vw = where.at_vehicle(_vehicle_label(table, index))
    rv: RawVehicle = convert(_merged(table, defaults, vw), RawVehicle, vw, "")
    errors = _vehicle_rules(rv, table, vw)
    said = {key for e in errors for key in re.findall(r"key '(\w+)'", str(e))}  # a rule already refused
    out_of_range = {k: v for k, v in out_of_bounds("vehicle", msgspec.structs.asdict(rv)).items() if k not in said}
    errors += [vw.error(line) for line in out_of_range.values()]
    gamma = _collect(errors, _heading, rv, vw)
    # Limits derived from an absurd speed or bank would be infinities: its bound line says enough.
    limits = None if limits_depend_on_bad(out_of_range) else _collect(errors, _limits, rv, vw)
    if errors:
        raise ScenarioError("\n".join(str(e) for e in errors))
    return VehicleSpec(
        id=rv.id,
        role=rv.role,
        position_m=(float(rv.position[0]), float(rv.position[1])),
        gamma_rad=float(wrap(gamma)),
        speed_mps=float(rv.speed),
        turn_rate_limits=limits[0],
        bank_limits_deg=limits[1],
        altitude_m=float(rv.altitude),
        orbit_radius_m=None if rv.orbit_radius is None else float(rv.orbit_radius),
        orbit_direction=(rv.orbit_direction or "auto") if rv.role == "leader" else "auto",
        senses=None if rv.senses is None else tuple(rv.senses),
        out_neighbour=rv.out_neighbour,
        aircraft=rv.aircraft,
        airspeed_range_mps=None if rv.airspeed_range is None else tuple(float(a) for a in rv.airspeed_range),
        gains=None if rv.gains is None else (float(rv.gains[0]), float(rv.gains[1])),
        autopilot=rv.autopilot,
    )


def _collect(errors: list, step, *args):
    try:
        return step(*args)
    except ScenarioError as exc:
        errors.append(exc)
        return None


def _merged(table: dict, defaults: dict, vw: Where) -> dict:
    """The vehicle's table with the [defaults] it does not override."""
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
        if key in FOLLOWER_ONLY_KEYS and table.get("role") == "leader":
            continue  # a default pair is for the followers; leaders fly their orbit
        merged[key] = value
    if "gamma" in merged and "course_deg" in merged:
        raise vw.error("keys 'gamma' and 'course_deg' both given (one through [defaults]): give one heading")
    return merged


def _heading(rv: RawVehicle, vw: Where) -> float:
    if rv.gamma is None and rv.course_deg is None:
        raise vw.error("missing heading: give 'gamma' (rad, CCW from east) or 'course_deg' (clockwise from north)")
    return rv.gamma if rv.gamma is not None else math.pi / 2 - math.radians(rv.course_deg)


def _limits(rv: RawVehicle, vw: Where) -> tuple[tuple[float, float], tuple[float, float]]:
    """((u_min, u_max) rad/s, (left, right) bank degrees) from whichever kind the vehicle gives."""
    if rv.turn_rate_limits is not None:
        lower, upper = rv.turn_rate_limits
        if lower >= 0 or upper <= 0:
            raise vw.error(f"key 'turn_rate_limits': need lower < 0 < upper (rad/s, + = left), got [{lower}, {upper}]")
        if problem := turn_rate_problem(lower, upper, rv.speed, "turn_rate_limits"):
            raise vw.error(problem)
        left, right = bank_limits_from_turn_rate(lower, upper, rv.speed)
        return (float(lower), float(upper)), (float(left), float(right))
    if rv.bank_limits_deg is not None:
        left, right = rv.bank_limits_deg
        if not (0 < left < 90 and 0 < right < 90):
            raise vw.error(f"key 'bank_limits_deg': need 0 < left, right < 90 degrees, got [{left}, {right}]")
        u_min, u_max = turn_rate_limits_from_bank(left, right, rv.speed)
        if problem := turn_rate_problem(u_min, u_max, rv.speed, "bank_limits_deg"):
            raise vw.error(problem)
        return (float(u_min), float(u_max)), (float(left), float(right))
    raise vw.error("missing limits: give 'turn_rate_limits' or 'bank_limits_deg' (here or in [defaults])")


def _vehicle_rules(rv: RawVehicle, table: dict, vw: Where) -> list[ScenarioError]:
    """The vehicle's own rules that do not depend on one another: every one it breaks."""
    bad = []
    if isinstance(rv.id, bool) or not 1 <= rv.id <= MAX_VEHICLE_ID:
        bad.append(f"key 'id': must be an integer 1..{MAX_VEHICLE_ID} (it is also the MAVLink system id)")
    if rv.speed <= 0:
        bad.append(f"key 'speed': must be > 0 m/s, got {rv.speed}")
    if rv.role == "follower":
        for key in LEADER_ONLY_KEYS:
            if key in table:
                bad.append(f"key {key!r}: only leaders have an orbit (followers take theirs from the graph)")
    if rv.role == "leader" and "gains" in table:
        bad.append("key 'gains': only followers use (C1, C2); leaders fly their orbit")
    if rv.gains is not None and not (rv.gains[0] > 0 and rv.gains[1] >= 0):
        bad.append(f"key 'gains': need [C1, C2] with C1 > 0 and C2 >= 0, got [{rv.gains[0]}, {rv.gains[1]}]")
    if rv.role == "leader" and rv.out_neighbour is not None:
        bad.append("key 'out_neighbour': leaders are sinks of the communication graph")
    if rv.orbit_radius is not None and rv.orbit_radius <= 0:
        bad.append(f"key 'orbit_radius': must be > 0 m, got {rv.orbit_radius}")
    if rv.senses is not None and rv.id in rv.senses:
        bad.append("key 'senses': a vehicle cannot list itself")
    if rv.out_neighbour is not None and rv.out_neighbour == rv.id:
        bad.append("key 'out_neighbour': a vehicle cannot be its own out-neighbour")
    if not re.fullmatch(r"[A-Za-z0-9][\w.-]*", rv.aircraft):
        # Whether the JSBSim backend can fly it is checked where JSBSim is (sim_bridge.airframes).
        bad.append(f"key 'aircraft': expected a JSBSim aircraft folder name such as 'c172x', got {rv.aircraft!r}")
    if rv.airspeed_range is not None and not 0 < rv.airspeed_range[0] <= rv.speed <= rv.airspeed_range[1]:
        low, high = rv.airspeed_range
        bad.append(f"key 'airspeed_range': need 0 < min <= speed ({rv.speed}) <= max m/s, got [{low}, {high}]")
    return [vw.error(b) for b in bad]


def _guidance(table: Any, where: Where) -> GuidanceSettings:
    g = convert(table, RawGuidance, where, "[guidance]")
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
    _refuse_out_of_bounds(where, "[guidance]", "guidance", g)
    return GuidanceSettings(
        c1=g.c1,
        c2=g.c2,
        graph=g.graph,
        sensing_range_m=math.inf if g.sensing_range is None else float(g.sensing_range),
        rate_hz=float(g.rate_hz),
        wind_mode=g.wind_mode,
    )


def _wind(table: Any, where: Where) -> WindSettings:
    w = convert(table, RawWind, where, "[wind]")
    design = w.speed if w.design_speed is None else w.design_speed
    for key, value in (("speed", w.speed), ("design_speed", design)):
        if not 0 <= value <= 100:
            raise where.error(f"[wind] key {key!r}: must be in [0, 100] m/s, got {value}")
    if design < w.speed:
        raise where.error(f"[wind] key 'design_speed': must be >= speed ({w.speed} m/s), got {design}")
    if isinstance(w.seed, bool) or w.seed < 0:
        raise where.error(f"[wind] key 'seed': must be an integer >= 0, got {w.seed!r}")
    return WindSettings(float(w.speed), float(w.from_deg) % 360.0, float(design), w.turbulence, int(w.seed))


# ArduPlane's documented ranges for the parameters these keys become (AC_Fence, Plane parameters),
# so a scenario that loads is one every vehicle accepts.
SAFETY_RANGES = {
    "fence_radius": (30.0, 10000.0, "m"),
    "fence_alt_min": (-100.0, 100.0, "m"),
    "fence_alt_max": (10.0, 1000.0, "m"),
    "fs_long_timeout": (1.0, 300.0, "s"),
    "min_vertical_separation": (0.0, 1000.0, "m"),
}


def _safety(table: Any, where: Where) -> SafetySettings:
    s = convert(table, RawSafety, where, "[safety]")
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


def _check_cross_vehicle(
    vehicles: tuple[VehicleSpec, ...], all_loaded: bool, has_leaders: bool, where: Where, problems: Problems
) -> None:
    """Rules between vehicles, over those that loaded (``all_loaded``: none was refused; else a
    missing leader or id may be one that was refused, and saying so would mislead)."""
    seen: set[int] = set()
    for v in vehicles:
        if v.id in seen:
            problems.add(
                where.at_vehicle(f"vehicle {v.id}").error("key 'id': duplicate id (ids are MAVLink system ids)")
            )
        seen.add(v.id)
    if all_loaded and not any(v.is_leader for v in vehicles):
        problems.add(where.error('no leader: at least one [[vehicle]] needs role = "leader"'))
    for v in vehicles:
        vw = where.at_vehicle(f"vehicle {v.id}")
        for other in v.senses or ():
            if other not in seen and all_loaded:
                problems.add(vw.error(f"key 'senses': no vehicle with id {other}"))
        if v.out_neighbour is not None and v.out_neighbour not in seen and all_loaded:
            problems.add(vw.error(f"key 'out_neighbour': no vehicle with id {v.out_neighbour}"))
        if v.is_leader and v.orbit_radius_m is None and not has_leaders:
            problems.add(vw.error("no 'orbit_radius' and no [leaders] section for Proposition 1: give one"))
