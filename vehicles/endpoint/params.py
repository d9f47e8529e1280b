"""The vehicle's parameters (PARAM protocol) as one declarative table, with bounds and cross-checks.

Names, ranges and defaults are ArduPlane 4.6's (:mod:`vehicles.arduplane`); ours are ``CN_*``. Every parameter has a documented ``[minimum, maximum]``;
``CROSS_CHECKS`` are the relations ArduPilot's pre-arm and parameter checks hold between them.
A PARAM_SET that breaks a bound or a check leaves the value as it was (``ParamStore.set``
returns the reason; the endpoint answers with the unchanged PARAM_VALUE and a STATUSTEXT).

ArduPilot sends integer parameters as their value cast to float with an integer type; we do
the same so ground stations decode them the ArduPilot way.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass

from vehicles.arduplane import (
    CN_ROLL_LEFT,
    CN_ROLL_RIGHT,
    CN_STEER_OWNER,
    DEFAULTS,
    FENCE_ALT_MAX_BIT,
    FENCE_ALT_MIN_BIT,
    FENCE_CIRCLE_BIT,
    FENCE_TYPES,
    PROFILES,
)
from vehicles.mavlink_profile import DATA_STREAMS, DEFAULT_STREAM_HZ, mavlink

REAL32 = mavlink.MAV_PARAM_TYPE_REAL32
INT16 = mavlink.MAV_PARAM_TYPE_INT16
INT8 = mavlink.MAV_PARAM_TYPE_INT8
MAX_STREAM_HZ = 50  # SRn_ rates and SET_MESSAGE_INTERVAL are capped here (ArduPilot's SRn_ maximum)


@dataclass(frozen=True)
class ParamSpec:
    name: str  # at most 16 characters
    type: int  # MAV_PARAM_TYPE
    minimum: float
    maximum: float
    read_only: bool = False
    doc: str = ""

    @property
    def integer(self) -> bool:
        return self.type != REAL32


@dataclass(frozen=True)
class CrossCheck:
    """A relation between parameters that must hold after every change."""

    names: tuple[str, ...]
    holds: Callable[[dict[str, float]], bool]
    text: str  # said in the STATUSTEXT when a PARAM_SET would break it (STATUSTEXT holds 50 characters)


INT32 = mavlink.MAV_PARAM_TYPE_INT32


def param_specs(
    n_links: int, bank_left_max_deg: float = 89.5, bank_right_max_deg: float = 89.5, profile: str = "arduplane"
) -> tuple:
    """Every parameter the vehicle has, in PARAM_REQUEST_LIST order, with its [min, max].

    Names and ranges are ArduPlane 4.6's (ArduPlane/Parameters.cpp, libraries/AP_FixedWing,
    libraries/AC_Fence; ranges from their ``@Range``). ``profile`` "arduplane" adds our ``CN_*``
    extensions (:data:`vehicles.arduplane.EXTENSION_PARAMS`), "strict" has ArduPlane's only.
    ``bank_*_max_deg``: the airframe's physical bank limits, the most a CN_ROLL_ limit may be (a
    parameter can tighten the damaged envelope, never widen it)."""
    if profile not in PROFILES:
        raise ValueError(f"vehicle profile {profile!r}: choose from {', '.join(PROFILES)}")
    specs = [
        ParamSpec("SYSID_THISMAV", INT16, 1, 250, read_only=True, doc="system id (the aircraft id)"),
        ParamSpec("SYSID_MYGCS", INT16, 1, 255, doc="ground station system id: its heartbeats hold off FS_GCS"),
        ParamSpec("ROLL_LIMIT_DEG", REAL32, 0, 90, doc="bank limit both ways (deg); the airframe may allow less"),
        ParamSpec("PTCH_LIM_MAX_DEG", REAL32, 0, 90, doc="highest pitch (deg) a forced pitch may command"),
        ParamSpec("PTCH_LIM_MIN_DEG", REAL32, -90, 0, doc="lowest pitch (deg) a forced pitch may command"),
        ParamSpec("AIRSPEED_CRUISE", REAL32, 5, 100, doc="target airspeed (m/s), within MIN..MAX"),
        ParamSpec("AIRSPEED_MIN", REAL32, 5, 100, doc="lowest airspeed GUIDED_CHANGE_SPEED accepts (m/s)"),
        ParamSpec("AIRSPEED_MAX", REAL32, 5, 100, doc="highest airspeed GUIDED_CHANGE_SPEED accepts (m/s)"),
        ParamSpec("WP_LOITER_RAD", REAL32, -32767, 32767, doc="loiter radius (m); negative: counter-clockwise"),
        ParamSpec("RTL_RADIUS", REAL32, -32767, 32767, doc="RTL circle radius (m; 0: WP_LOITER_RAD; <0: CCW)"),
        ParamSpec("RTL_ALTITUDE", REAL32, -1, 5000, doc="RTL altitude above home (m; -1: keep the altitude)"),
        ParamSpec("THR_FAILSAFE", INT8, 0, 1, doc="RC failsafe on (1) or off (0)"),
        ParamSpec("FS_SHORT_ACTN", INT8, 0, 3, doc="short (RC) failsafe: 0 best guess, 1 CIRCLE, 2 glide, 3 off"),
        ParamSpec("FS_SHORT_TIMEOUT", REAL32, 1, 100, doc="s of lost RC before the short failsafe"),
        ParamSpec("FS_LONG_ACTN", INT8, 0, 2, doc="long failsafe: 0 continue, 1 RTL, 2 glide (FBWA)"),
        ParamSpec("FS_LONG_TIMEOUT", REAL32, 1, 300, doc="s of lost RC or GCS heartbeats before FS_LONG_ACTN"),
        ParamSpec("FS_GCS_ENABL", INT8, 0, 3, doc="GCS failsafe: 0 off, 1 heartbeat, 2 +RSSI, 3 AUTO only"),
        ParamSpec("FENCE_ENABLE", INT8, 0, 1, doc="geofence on (1) or off (0)"),
        ParamSpec("FENCE_TYPE", INT8, 0, FENCE_TYPES, doc="bitmask: 1 max alt, 2 circle, 4 polygon, 8 min alt"),
        ParamSpec("FENCE_RADIUS", REAL32, 30, 10000, doc="circle fence radius about home (m)"),
        ParamSpec("FENCE_ALT_MIN", REAL32, -100, 100, doc="altitude floor above home (m)"),
        ParamSpec("FENCE_ALT_MAX", REAL32, 10, 1000, doc="altitude ceiling above home (m)"),
        ParamSpec("FENCE_ACTION", INT8, 0, 1, doc="on breach: 0 report only, 1 RTL"),
    ]
    if profile == "arduplane":
        specs += [
            ParamSpec(CN_ROLL_LEFT, REAL32, 1, bank_left_max_deg, doc="ours: bank limit left (deg), <= physical"),
            ParamSpec(CN_ROLL_RIGHT, REAL32, 1, bank_right_max_deg, doc="ours: bank limit right (deg), <= physical"),
            ParamSpec(CN_STEER_OWNER, INT32, 0, 65535, read_only=True, doc="ours: steering owner sysid*256+compid"),
        ]
    for n in range(n_links):
        for _stream, (suffix, _ids) in sorted(DATA_STREAMS.items()):
            specs.append(ParamSpec(f"SR{n}_{suffix}", INT8, 0, MAX_STREAM_HZ, doc=f"link {n} stream rate (Hz)"))
    return tuple(specs)


def initial_values(
    specs, system_id: int, physical_deg: tuple[float, float], cruise_mps: float, airspeed_range_mps
) -> dict[str, float]:
    """Starting values for ``specs``: ArduPlane's defaults (:data:`vehicles.arduplane.DEFAULTS`)
    and the airframe's own: SYSID_THISMAV, AIRSPEED_CRUISE/MIN/MAX from the scenario,
    ROLL_LIMIT_DEG at the larger physical limit (ArduPlane's default is 45; the airframe's
    stronger side may bank further, its weaker side is clipped by physics, or by our
    CN_ROLL_LFT/RGT_DEG at their physical values) and the SRn_ stream rates."""
    left_deg, right_deg = physical_deg
    lo, hi = airspeed_range_mps
    values = {
        **DEFAULTS,
        "SYSID_THISMAV": float(system_id),
        "ROLL_LIMIT_DEG": float(min(90.0, max(left_deg, right_deg))),
        "AIRSPEED_CRUISE": float(cruise_mps),
        "AIRSPEED_MIN": float(lo),
        "AIRSPEED_MAX": float(hi),
        CN_ROLL_LEFT: float(left_deg),
        CN_ROLL_RIGHT: float(right_deg),
        CN_STEER_OWNER: 0.0,
    }
    for spec in specs:
        if spec.name.startswith("SR") and spec.name not in values:
            suffix = spec.name.split("_", 1)[1]
            ids = next(ids for group, ids in DATA_STREAMS.values() if group == suffix)
            values[spec.name] = float(round(DEFAULT_STREAM_HZ.get(ids[0], 0.0)))
    names = {spec.name for spec in specs}
    return {k: v for k, v in values.items() if k in names}


def _fence_on(v: dict, bit: int) -> bool:
    return v["FENCE_ENABLE"] == 1 and int(v["FENCE_TYPE"]) & bit != 0


def _loiter_radius(v: dict) -> float:
    return abs(v["RTL_RADIUS"]) or abs(v["WP_LOITER_RAD"])


# ArduPilot's relations between parameters (pre-arm and parameter checks), plus the ones our
# fence and RTL need so that returning home never breaches the fence by itself.
CROSS_CHECKS: tuple[CrossCheck, ...] = (
    CrossCheck(
        ("AIRSPEED_MIN", "AIRSPEED_MAX"),
        lambda v: v["AIRSPEED_MIN"] < v["AIRSPEED_MAX"],
        "AIRSPEED_MIN >= AIRSPEED_MAX",
    ),
    CrossCheck(
        ("AIRSPEED_CRUISE", "AIRSPEED_MIN", "AIRSPEED_MAX"),
        lambda v: v["AIRSPEED_MIN"] <= v["AIRSPEED_CRUISE"] <= v["AIRSPEED_MAX"],
        "cruise outside AIRSPEED_MIN..MAX",
    ),
    CrossCheck(("FENCE_TYPE",), lambda v: int(v["FENCE_TYPE"]) & ~FENCE_TYPES == 0, "FENCE_TYPE bits are 1, 2, 4, 8"),
    CrossCheck(
        ("FENCE_ALT_MIN", "FENCE_ALT_MAX"),
        lambda v: v["FENCE_ALT_MIN"] < v["FENCE_ALT_MAX"],
        "FENCE_ALT_MIN >= FENCE_ALT_MAX",
    ),
    CrossCheck(
        ("RTL_ALTITUDE", "FENCE_ENABLE", "FENCE_TYPE", "FENCE_ALT_MIN", "FENCE_ALT_MAX"),
        lambda v: (
            v["RTL_ALTITUDE"] < 0
            or (
                (not _fence_on(v, FENCE_ALT_MIN_BIT) or v["RTL_ALTITUDE"] >= v["FENCE_ALT_MIN"])
                and (not _fence_on(v, FENCE_ALT_MAX_BIT) or v["RTL_ALTITUDE"] <= v["FENCE_ALT_MAX"])
            )
        ),
        "RTL_ALTITUDE outside the fence",
    ),
    CrossCheck(
        ("RTL_RADIUS", "WP_LOITER_RAD", "FENCE_ENABLE", "FENCE_TYPE", "FENCE_RADIUS"),
        lambda v: not _fence_on(v, FENCE_CIRCLE_BIT) or _loiter_radius(v) < v["FENCE_RADIUS"],
        "RTL circle outside FENCE_RADIUS",
    ),
)


class ParamStore:
    """Values of a parameter table; changes only through :meth:`set`, which checks everything."""

    def __init__(self, specs, values: dict[str, float], checks=CROSS_CHECKS):
        self.specs = {p.name: p for p in specs}
        self.order = [p.name for p in specs]
        self._index = {name: i for i, name in enumerate(self.order)}
        self.checks = tuple(checks)
        missing = [name for name in self.order if name not in values]
        if missing:
            raise KeyError(f"no initial value for {', '.join(missing)}")
        self.values = {name: float(values[name]) for name in self.order}

    def __getitem__(self, name: str) -> float:
        return self.values[name]

    def __contains__(self, name: str) -> bool:
        return name in self.values

    def index(self, name: str) -> int:
        return self._index[name]

    def refusal(self, name: str, value: float) -> str | None:
        """Why ``name = value`` cannot be set (None: it can)."""
        spec = self.specs[name]
        if spec.read_only:
            return f"{name} is read-only"
        if not (math.isfinite(value) and spec.minimum <= value <= spec.maximum):
            return f"{name}: {value:g} not in [{spec.minimum:g}, {spec.maximum:g}]"
        if spec.integer:
            value = float(round(value))
        trial = {**self.values, name: value}
        for check in self.checks:
            if name in check.names and not check.holds(trial):
                return f"{name}: {check.text}"
        return None

    def set(self, name: str, value: float) -> str | None:
        """Set ``name`` if allowed; returns the refusal reason, or None when set."""
        reason = self.refusal(name, value)
        if reason is None:
            self.values[name] = float(round(value)) if self.specs[name].integer else float(value)
        return reason

    def set_many(self, values: dict[str, float]) -> str | None:
        """Set several at once (initial values from a scenario): bounds per value, then every
        cross-check on the result; all or nothing. Returns the first refusal, or None."""
        trial = dict(self.values)
        for name, value in values.items():
            if name not in self.specs:
                return f"no parameter {name}"
            spec = self.specs[name]
            if not (math.isfinite(value) and spec.minimum <= value <= spec.maximum):
                return f"{name}: {value:g} not in [{spec.minimum:g}, {spec.maximum:g}]"
            trial[name] = float(round(value)) if spec.integer else float(value)
        for check in self.checks:
            if not check.holds(trial):
                return check.text
        self.values = trial
        return None

    def force(self, name: str, value: float) -> None:
        """Set without a PARAM_SET's checks (the vehicle's own bookkeeping, e.g. SRn_ from a
        REQUEST_DATA_STREAM that was already checked)."""
        self.values[name] = float(value)

    def value_message(self, name: str):
        spec = self.specs[name]
        return mavlink.MAVLink_param_value_message(
            name.encode(), self.values[name], spec.type, len(self.order), self._index[name]
        )
