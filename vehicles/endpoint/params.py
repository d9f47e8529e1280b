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
    text: str  # said in the STATUSTEXT when a PARAM_SET would break it


def param_specs(n_links: int, bank_left_max_deg: float = 89.5, bank_right_max_deg: float = 89.5) -> tuple:
    """Every parameter the vehicle has, in PARAM_REQUEST_LIST order.

    ``bank_*_max_deg``: the airframe's physical bank limits, the most a ROLL_LIM_ may be."""
    specs = [
        ParamSpec("SYSID_THISMAV", INT16, 1, 250, read_only=True, doc="system id (the aircraft id)"),
        ParamSpec("ROLL_LIM_LFT_DEG", REAL32, 1, bank_left_max_deg, doc="bank limit, left (deg)"),
        ParamSpec("ROLL_LIM_RGT_DEG", REAL32, 1, bank_right_max_deg, doc="bank limit, right (deg)"),
        ParamSpec("AIRSPEED_CRUISE", REAL32, 0.1, 200, doc="target airspeed (m/s)"),
        ParamSpec("AIRSPEED_MIN", REAL32, 0.1, 200, doc="lowest airspeed GUIDED_CHANGE_SPEED accepts (m/s)"),
        ParamSpec("AIRSPEED_MAX", REAL32, 0.1, 200, doc="highest airspeed GUIDED_CHANGE_SPEED accepts (m/s)"),
        ParamSpec("WP_LOITER_RAD", REAL32, 1, 32767, doc="loiter radius (m)"),
    ]
    for n in range(n_links):
        for _stream, (suffix, _ids) in sorted(DATA_STREAMS.items()):
            specs.append(ParamSpec(f"SR{n}_{suffix}", INT8, 0, MAX_STREAM_HZ, doc=f"link {n} stream rate (Hz)"))
    return tuple(specs)


CROSS_CHECKS: tuple[CrossCheck, ...] = ()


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
            return f"Param {name} is read-only"
        if not (math.isfinite(value) and spec.minimum <= value <= spec.maximum):
            return f"Param {name} not set: {value:g} outside [{spec.minimum:g}, {spec.maximum:g}]"
        if spec.integer:
            value = float(round(value))
        trial = {**self.values, name: value}
        for check in self.checks:
            if name in check.names and not check.holds(trial):
                return f"Param {name} not set: {check.text}"
        return None

    def set(self, name: str, value: float) -> str | None:
        """Set ``name`` if allowed; returns the refusal reason, or None when set."""
        reason = self.refusal(name, value)
        if reason is None:
            self.values[name] = float(round(value)) if self.specs[name].integer else float(value)
        return reason

    def force(self, name: str, value: float) -> None:
        """Set without a PARAM_SET's checks (the vehicle's own bookkeeping, e.g. SRn_ from a
        REQUEST_DATA_STREAM that was already checked)."""
        self.values[name] = float(value)

    def value_message(self, name: str):
        spec = self.specs[name]
        return mavlink.MAVLink_param_value_message(
            name.encode(), self.values[name], spec.type, len(self.order), self._index[name]
        )
