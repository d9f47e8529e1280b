"""Which of the jsbsim wheel's airframes the bridge can fly, and why not the others.

The bridge's loops (bank -> aileron with rudder, pitch -> elevator, airspeed -> throttle) fit a
single-engine propeller fixed-wing: one throttle, ailerons, elevator and rudder. The static
check reads the airframe's XML (propulsion: engine and thruster files; aerodynamics: ailerons;
metrics: a wing); the dynamic check trims a throwaway model at the requested speed and altitude.
Both answer with one line a user can act on.
"""

import json
import math
import os
import re
from dataclasses import dataclass
from functools import cache, lru_cache
from pathlib import Path

from .errors import SimulatorError

FT_M = 0.3048
DEFAULT_AIRCRAFT = "c172x"
# Trim-probe grid (true airspeed, m/s): coarse on purpose, the range it reports is a guide.
PROBE_SPEEDS_MPS = tuple(float(v) for v in range(16, 82, 4))
_ENGINE_KINDS = {"piston_engine": "piston", "turboprop_engine": "turboprop", "electric_engine": "electric"}
_NON_PROP_ENGINES = {"turbine_engine": "a jet (turbine engine)", "rocket_engine": "a rocket"}


@lru_cache(maxsize=1)
def wheel_root() -> Path:
    import jsbsim  # heavy; only when asked

    return Path(jsbsim.get_default_root_dir())


@lru_cache(maxsize=1)
def wheel_airframes() -> tuple[str, ...]:
    """Every folder under the wheel's ``aircraft/`` that holds ``<name>/<name>.xml``."""
    folder = wheel_root() / "aircraft"
    return tuple(sorted(p.name for p in folder.iterdir() if (p / f"{p.name}.xml").is_file()))


def _root_tag(path: Path | None) -> str | None:
    """The root element's tag of the XML file at ``path``; None if there is no file (``path``
    None: no such part) or no tag."""
    if path is None:
        return None
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None
    text = re.sub(r"<!--.*?-->", "", text, flags=re.S)
    m = re.search(r"<\s*([A-Za-z_][\w-]*)(?=[\s>/])", re.sub(r"<\?.*?\?>", "", text, flags=re.S))
    return m.group(1) if m else None


def _part_file(aircraft: str, kind: str, name: str) -> Path | None:
    # JSBSim looks in the aircraft's own Engines/ folder first, then the shared engine/ folder.
    for folder in (wheel_root() / "aircraft" / aircraft / "Engines", wheel_root() / "engine"):
        p = folder / f"{name}.xml"
        if p.is_file():
            return p
    return None


@dataclass(frozen=True)
class Airframe:
    name: str
    engine: str  # "piston" | "turboprop" | "electric"
    wingspan_m: float


@cache
def inspect(name: str) -> Airframe:
    """The airframe ``name`` if its XML describes a single-engine propeller fixed-wing; else
    raise :class:`SimulatorError` with the reason in one line."""
    if name not in wheel_airframes():
        raise SimulatorError(f"aircraft {name!r} is not in the jsbsim wheel's aircraft folder (see `mission aircraft`)")
    text = (wheel_root() / "aircraft" / name / f"{name}.xml").read_text(encoding="utf-8", errors="replace")
    text = re.sub(r"<!--.*?-->", "", text, flags=re.S)
    engines = re.findall(r"<engine\s+file\s*=\s*\"([^\"]+)\"", text)
    thrusters = re.findall(r"<thruster\s+file\s*=\s*\"([^\"]+)\"", text)
    if not engines:
        raise SimulatorError(f"aircraft {name!r} has no engine (a glider or balloon): the stack flies powered aircraft")
    if len(engines) > 1:
        raise SimulatorError(
            f"aircraft {name!r} has {len(engines)} engines: the stack flies single-engine aircraft (one throttle)"
        )
    tag = _root_tag(_part_file(name, "engine", engines[0]) or Path("/nonexistent"))
    if tag in _NON_PROP_ENGINES:
        raise SimulatorError(f"aircraft {name!r} is {_NON_PROP_ENGINES[tag]}: the stack flies propeller aircraft")
    if tag not in _ENGINE_KINDS:
        raise SimulatorError(
            f"aircraft {name!r}: engine {engines[0]!r} is {tag or 'unreadable'}, not a piston/turboprop"
        )
    ttag = _root_tag(_part_file(name, "thruster", thrusters[0])) if thrusters else None
    if ttag != "propeller":
        raise SimulatorError(
            f"aircraft {name!r}: its thruster is {ttag or 'missing'}, not a propeller (the stack flies propeller aircraft)"
        )
    if not re.search(r"aileron", text, flags=re.I):
        raise SimulatorError(f"aircraft {name!r} has no ailerons: the stack's bank loop needs them")
    span = re.search(r"<wingspan\s+unit\s*=\s*\"(\w+)\"\s*>\s*([\d.eE+-]+)", text)
    span_m = 0.0
    if span:
        span_m = float(span.group(2)) * (1.0 if span.group(1).upper() == "M" else FT_M)
    if not span_m > 0.0:
        raise SimulatorError(f"aircraft {name!r} has no wing (metrics/wingspan): the stack flies fixed-wings")
    return Airframe(name, _ENGINE_KINDS[tag], span_m)


def load_model(aircraft: str, dt_s: float):
    """A fresh ``FGFDMExec`` with ``aircraft`` loaded, output off (some files declare a CSV)."""
    import jsbsim

    from .quiet import silence_jsbsim

    silence_jsbsim()
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    try:
        ok = fdm.load_model(aircraft)
    except jsbsim.BaseError as e:
        raise SimulatorError(f"JSBSim backend: cannot load aircraft {aircraft!r}: {e}") from e
    if not ok:
        raise SimulatorError(f"JSBSim backend: cannot load aircraft {aircraft!r}")
    fdm.set_dt(dt_s)
    # Some files declare a CSV output in the cwd: point the first at the null device (disabling
    # alone still creates the file); files without one refuse the call, which is fine.
    try:
        fdm.set_output_filename(0, os.devnull)
    except Exception:  # noqa: BLE001 -- jsbsim raises its own untyped error for "no such output"
        pass
    fdm.disable_output()
    return fdm


def set_level_ic(fdm, tas_mps: float, alt_m: float, terrain_m: float, yaw_rad: float = 0.0) -> None:
    fdm["ic/h-sl-ft"] = alt_m / FT_M
    fdm["ic/terrain-elevation-ft"] = terrain_m / FT_M
    fdm["ic/psi-true-rad"] = yaw_rad
    fdm["ic/vn-fps"] = tas_mps * math.cos(yaw_rad) / FT_M
    fdm["ic/ve-fps"] = tas_mps * math.sin(yaw_rad) / FT_M
    fdm["ic/vd-fps"] = 0.0


def trims(fdm, tas_mps: float, alt_m: float, terrain_m: float) -> bool:
    """Does ``fdm`` trim straight and level at this true airspeed and altitude?"""
    import jsbsim

    set_level_ic(fdm, tas_mps, alt_m, terrain_m)
    try:
        if not fdm.run_ic():
            return False
        fdm["propulsion/set-running"] = -1
        fdm["simulation/do_simple_trim"] = 1
    except jsbsim.BaseError:  # trim failure, or a model that cannot even initialise (L17)
        fdm["propulsion/set-running"] = -1
        return False
    return True


@cache
def trim_range(name: str, alt_m: float = 600.0, terrain_m: float = 500.0) -> tuple[float, float] | None:
    """``(lowest, highest)`` true airspeed (m/s) on :data:`PROBE_SPEEDS_MPS` at which ``name``
    trims straight and level at ``alt_m``, or None. One throwaway model; cached per process."""
    inspect(name)
    fdm = load_model(name, 1.0 / 120.0)
    fdm["ic/lat-geod-deg"] = 47.0
    fdm["ic/long-gc-deg"] = 8.0
    ok = [v for v in PROBE_SPEEDS_MPS if trims(fdm, v, alt_m, terrain_m)]
    return (ok[0], ok[-1]) if ok else None


# -- the shipped, measured table (python -m sim_bridge.survey) --------------------------------
TABLE_PATH = Path(__file__).with_name("airframes.json")
_probing = False  # the survey re-measures: the shipped table must not answer for it


@lru_cache(maxsize=1)
def table() -> dict[str, dict]:
    """The survey's rows by airframe name ({} if the table is missing or unreadable)."""
    try:
        return json.loads(TABLE_PATH.read_text())["airframes"]
    except (OSError, ValueError, KeyError):
        return {}


class probing:
    """Context: answer :func:`envelope` by probing, not from the shipped table (the survey)."""

    def __enter__(self):
        global _probing
        self._was, _probing = _probing, True

    def __exit__(self, *exc):
        global _probing
        _probing = self._was


def envelope(name: str, alt_m: float = 600.0, terrain_m: float = 500.0) -> tuple[float, float]:
    """``(lowest, highest)`` trim speed (m/s TAS) of an airframe the stack flies; else raise
    :class:`SimulatorError` with the reason in one line. From the shipped table when it has
    the airframe (cheap), else by probing (slow: up to a minute)."""
    inspect(name)
    row = None if _probing else table().get(name)
    if row is not None:
        if not row.get("flies"):
            raise SimulatorError(row.get("reason") or f"aircraft {name!r} is refused (see `mission aircraft`)")
        lo, hi = row["trim_range_mps"]
        return float(lo), float(hi)
    rng = trim_range(name, alt_m, terrain_m)
    if rng is None:
        raise SimulatorError(f"aircraft {name!r} trims at no speed of 16..80 m/s at {alt_m:g} m")
    return rng


def check_flyable(name: str, tas_mps: float, bank_left_deg: float, bank_right_deg: float) -> None:
    """Refuse, in one line, an airframe / speed / bank limits the stack cannot fly (the scenario
    check; from the shipped table, so cheap)."""
    lo, hi = envelope(name)
    if not lo <= tas_mps <= hi:
        raise SimulatorError(
            f"aircraft {name!r} does not trim at {tas_mps:g} m/s: it trims {lo:g}..{hi:g} m/s (true airspeed, "
            "at 600 m; see `mission aircraft`)"
        )
    held = (table().get(name) or {}).get("bank_held_deg")
    if held is not None and max(bank_left_deg, bank_right_deg) > held + 1e-9:
        raise SimulatorError(
            f"aircraft {name!r} holds banks up to {held:g}° within the stack's accuracy; bank limits "
            f"{bank_left_deg:g}/{bank_right_deg:g}° ask for more (see `mission aircraft`)"
        )
