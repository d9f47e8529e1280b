"""The vehicle's parameters (PARAM protocol) as one declarative table, with bounds and cross-checks.

Names follow ArduPlane where it has one. Every parameter has a documented ``[minimum, maximum]``;
``CROSS_CHECKS`` are the relations ArduPilot's pre-arm and parameter checks hold between them.
A PARAM_SET that breaks a bound or a check leaves the value as it was (``ParamStore.set``
returns the reason; the endpoint answers with the unchanged PARAM_VALUE and a STATUSTEXT).

ArduPilot sends integer parameters as their value cast to float with an integer type; we do
the same so ground stations decode them the ArduPilot way.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass

from vehicles.mavlink_profile import DATA_STREAMS, mavlink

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

# FENCE_TYPE bits (ArduPilot AC_Fence) this vehicle enforces.
FENCE_ALT_MAX_BIT, FENCE_CIRCLE_BIT, FENCE_ALT_MIN_BIT = 1, 2, 8
FENCE_TYPES = FENCE_ALT_MAX_BIT | FENCE_CIRCLE_BIT | FENCE_ALT_MIN_BIT
FS_LONG_ACTIONS = {0: "loiter", 1: "RTL", 2: "glide (FBWA)"}  # FS_LONG_ACTN
FENCE_ACTIONS = {0: "report", 1: "RTL"}  # FENCE_ACTION


def param_specs(n_links: int, bank_left_max_deg: float = 89.5, bank_right_max_deg: float = 89.5) -> tuple:
    """Every parameter the vehicle has, in PARAM_REQUEST_LIST order, with its [min, max].

    ``bank_*_max_deg``: the airframe's physical bank limits, the most a ROLL_LIM_ may be (a
    parameter can tighten the damaged envelope, never widen it)."""
    specs = [
        ParamSpec("SYSID_THISMAV", INT16, 1, 250, read_only=True, doc="system id (the aircraft id)"),
        ParamSpec("ROLL_LIM_LFT_DEG", REAL32, 1, bank_left_max_deg, doc="bank limit left (deg), <= physical"),
        ParamSpec("ROLL_LIM_RGT_DEG", REAL32, 1, bank_right_max_deg, doc="bank limit right (deg), <= physical"),
        ParamSpec("AIRSPEED_CRUISE", REAL32, 1, 200, doc="target airspeed (m/s), within MIN..MAX"),
        ParamSpec("AIRSPEED_MIN", REAL32, 1, 200, doc="lowest airspeed GUIDED_CHANGE_SPEED accepts (m/s)"),
        ParamSpec("AIRSPEED_MAX", REAL32, 1, 200, doc="highest airspeed GUIDED_CHANGE_SPEED accepts (m/s)"),
        ParamSpec("WP_LOITER_RAD", REAL32, 1, 32767, doc="loiter radius (m)"),
        ParamSpec("RTL_RADIUS", REAL32, 0, 32767, doc="RTL circle radius about home (m; 0: WP_LOITER_RAD)"),
        ParamSpec("RTL_ALTITUDE", REAL32, -1, 5000, doc="RTL altitude above home (m; -1: keep the altitude)"),
        ParamSpec("FS_LONG_TIMEOUT", REAL32, 1, 300, doc="s of loitering without setpoints before FS_LONG_ACTN"),
        ParamSpec("FS_LONG_ACTN", INT8, 0, 2, doc="long failsafe: 0 keep loitering, 1 RTL, 2 glide (FBWA)"),
        ParamSpec("FENCE_ENABLE", INT8, 0, 1, doc="geofence on (1) or off (0)"),
        ParamSpec("FENCE_TYPE", INT8, 0, FENCE_TYPES, doc="bitmask: 1 max altitude, 2 circle, 8 min altitude"),
        ParamSpec("FENCE_RADIUS", REAL32, 30, 10000, doc="circle fence radius about home (m)"),
        ParamSpec("FENCE_ALT_MIN", REAL32, -100, 100, doc="altitude floor above home (m)"),
        ParamSpec("FENCE_ALT_MAX", REAL32, 10, 1000, doc="altitude ceiling above home (m)"),
        ParamSpec("FENCE_ACTION", INT8, 0, 1, doc="on breach: 0 report only, 1 RTL"),
        ParamSpec(
            "STEER_OWNER", INT32, 0, 65535, read_only=True, doc="GUIDED steering owner: sysid*256+compid, 0 none"
        ),
    ]
    for n in range(n_links):
        for _stream, (suffix, _ids) in sorted(DATA_STREAMS.items()):
            specs.append(ParamSpec(f"SR{n}_{suffix}", INT8, 0, MAX_STREAM_HZ, doc=f"link {n} stream rate (Hz)"))
    return tuple(specs)


def _fence_on(v: dict, bit: int) -> bool:
    return v["FENCE_ENABLE"] == 1 and int(v["FENCE_TYPE"]) & bit != 0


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
    CrossCheck(("FENCE_TYPE",), lambda v: int(v["FENCE_TYPE"]) & ~FENCE_TYPES == 0, "FENCE_TYPE bits are 1, 2, 8"),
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
                (not _fence_on(v, FENCE_ALT_MIN_BIT) or v["RTL_ALTITUDE"] > v["FENCE_ALT_MIN"])
                and (not _fence_on(v, FENCE_ALT_MAX_BIT) or v["RTL_ALTITUDE"] < v["FENCE_ALT_MAX"])
            )
        ),
        "RTL_ALTITUDE outside the fence",
    ),
    CrossCheck(
        ("RTL_RADIUS", "WP_LOITER_RAD", "FENCE_ENABLE", "FENCE_TYPE", "FENCE_RADIUS"),
        lambda v: not _fence_on(v, FENCE_CIRCLE_BIT) or (v["RTL_RADIUS"] or v["WP_LOITER_RAD"]) < v["FENCE_RADIUS"],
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
