"""``--fault T:ACTION:ID[:DURATION_S]``: the fault schedule of `mission swarm` (docs/guides/hosts-and-faults.md#faults).

T and DURATION are vehicle seconds (the aircraft's own clocks, docs/ARCHITECTURE.md#time), T counted from the
start of the flight. DURATION is required where the fault ends by itself (``stop-agent``:
SIGSTOP, then SIGCONT; ``restart-agent``: SIGKILL, then the same agent command again;
``partition``: cut, then heal; ``rc-loss``: the vehicle's emulated RC
link lost, then back), optional for ``restart-router`` (the
router's downtime, default 0), refused for the permanent ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mission.errors import MissionError

ACTIONS = (
    "kill-agent", "stop-agent", "restart-agent", "kill-vehicle", "partition", "restart-router", "kill-router", "rc-loss",
)  # fmt: skip
NEEDS_DURATION = ("stop-agent", "restart-agent", "partition", "rc-loss")
TAKES_DURATION = (*NEEDS_DURATION, "restart-router")
PERMANENT = ("kill-agent", "kill-vehicle", "kill-router")  # the aircraft leaves the swarm
# Faults the vehicle process carries out (`mission vehicle --control-stdin`): rc-loss, its
# emulated RC receiver link lost for DURATION.
VEHICLE_CONTROL_FAULTS = ("rc-loss",)


class FaultError(MissionError):
    """A ``--fault`` value is malformed or does not fit the scenario."""


@dataclass(frozen=True)
class Fault:
    at_s: float
    action: str
    id: int
    duration_s: float | None = None

    @property
    def ends_s(self) -> float | None:
        """When the fault is over (vehicle s), None if it never is."""
        if self.action in PERMANENT:
            return None
        return self.at_s + (self.duration_s or 0.0)

    def __str__(self) -> str:
        tail = "" if self.duration_s is None else f":{self.duration_s:g}"
        return f"{self.at_s:g}:{self.action}:{self.id}{tail}"


def parse_fault(text: str) -> Fault:
    """``"20:partition:3:10"`` -> Fault(20.0, "partition", 3, 10.0); one clear error otherwise."""
    parts = text.strip().split(":")
    if len(parts) not in (3, 4):
        raise FaultError(f"--fault {text!r}: expected T:ACTION:ID[:DURATION_S], e.g. 20:partition:3:10")
    t_text, action, id_text = parts[:3]
    try:
        at = float(t_text)
    except ValueError:
        raise FaultError(f"--fault {text!r}: time {t_text!r} is not a number (vehicle seconds)") from None
    if not math.isfinite(at) or at < 0:
        raise FaultError(f"--fault {text!r}: time must be a finite number >= 0")
    if action not in ACTIONS:
        raise FaultError(f"--fault {text!r}: unknown action {action!r} (one of {', '.join(ACTIONS)})")
    try:
        aircraft = int(id_text)
    except ValueError:
        raise FaultError(f"--fault {text!r}: aircraft id {id_text!r} is not an integer") from None
    duration = None
    if len(parts) == 4:
        if action not in TAKES_DURATION:
            raise FaultError(f"--fault {text!r}: {action} is permanent and takes no duration")
        try:
            duration = float(parts[3])
        except ValueError:
            raise FaultError(f"--fault {text!r}: duration {parts[3]!r} is not a number (vehicle seconds)") from None
        if not math.isfinite(duration) or duration <= 0:
            raise FaultError(f"--fault {text!r}: duration must be a finite number > 0")
    elif action in NEEDS_DURATION:
        raise FaultError(f"--fault {text!r}: {action} needs a duration (T:{action}:ID:DURATION_S)")
    return Fault(at, action, aircraft, duration)


def check_schedule(faults: list[Fault], ids, duration_s: float) -> None:
    """Refuse ids not in the scenario and faults that would start after the flight ends."""
    known = set(ids)
    for f in faults:
        if f.id not in known:
            raise FaultError(f"--fault {f}: no aircraft {f.id} in the scenario (ids: {sorted(known)})")
        if f.at_s >= duration_s:
            raise FaultError(f"--fault {f}: at {f.at_s:g} s, but the flight lasts {duration_s:g} s")
