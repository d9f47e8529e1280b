"""Physical bounds on every number a scenario file gives (docs/reference/scenario.md#bounds).

The loader's other rules say what is *meaningful* (a speed > 0, lower < 0 < upper); these say
what is *physical* for a small fixed-wing swarm, with margins of orders of magnitude. They exist
because a value that is meaningful but absurd (a speed of 1e-306 m/s, an orbit of 1e-300 m, a
billion seconds at a microsecond step) does not fail in the loader: it fails later as an
infinity, a numpy traceback or a run that never ends. Pure data and arithmetic, no I/O.
"""

import math
from typing import TypeGuard

# (lower, upper, unit) per key, per table; a pair such as `position` is bounded element-wise.
# Limits that are signed (turn rates) are bounded in magnitude: `turn_rate_limits` below.
SECTION_BOUNDS: dict[str, dict[str, tuple[float, float, str]]] = {
    "world": {"target": (-1e6, 1e6, "m")},
    "world.origin": {"alt": (-1000.0, 10000.0, "m")},
    "guidance": {
        "c1": (0.0, 1000.0, "1/s"),
        "c2": (0.0, 1000.0, "1/s"),
        "sensing_range": (1.0, 1e7, "m"),
        "rate_hz": (0.1, 1000.0, "Hz"),
    },
    "sim": {"duration": (1e-6, 1e6, "s"), "dt": (1e-6, 10.0, "s")},
    "leaders": {"beta": (1e-3, 1e3, ""), "alpha": (-1e4, 1e4, "m")},
    "vehicle": {
        "position": (-1e6, 1e6, "m"),
        "gamma": (-100.0, 100.0, "rad"),
        "course_deg": (-3600.0, 3600.0, "degrees"),
        "speed": (0.5, 500.0, "m/s"),
        "bank_limits_deg": (0.1, 89.0, "degrees"),
        "orbit_radius": (1.0, 1e6, "m"),
        "altitude": (-1000.0, 20000.0, "m"),
    },
}
# |u| of either turn-rate limit, given or derived from the bank limits at the vehicle's speed.
TURN_RATE_BOUNDS = (1e-4, 100.0, "rad/s")
# duration / dt: the batch simulator's steps. Ten million is an hour at 0.4 ms, and a minute or two
# of numba for a small swarm; past it a typo (1e9 s at 1e-6 s) would run for years without a word.
MAX_STEPS = 10_000_000

_VEHICLE_KEYS_FOR_LIMITS = ("speed", "bank_limits_deg", "turn_rate_limits")


def _number(value) -> TypeGuard[int | float]:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _in(value: float, lo: float, hi: float) -> bool:
    return lo <= value <= hi  # False for NaN, which the loader has already refused on its own


def out_of_bounds(section: str, values: dict) -> dict[str, str]:
    """{key: problem} for every number of ``values`` (a table of ``section``) outside its bounds.

    Non-numbers are skipped: their type is the schema's to refuse.
    """
    found = {}
    for key, (lo, hi, unit) in SECTION_BOUNDS.get(section, {}).items():
        value = values.get(key)
        items = value if isinstance(value, list | tuple) else [value]
        bad = [x for x in items if _number(x) and not _in(float(x), lo, hi)]
        if bad:
            found[key] = f"key {key!r}: must be in [{lo:g}, {hi:g}] {unit}".rstrip() + f", got {_shown(value)}"
    return found


def turn_rate_problem(u_min: float, u_max: float, speed: float, key: str) -> str | None:
    """The line for turn-rate limits (given, or from the bank limits at ``speed``) out of bounds."""
    lo, hi, unit = TURN_RATE_BOUNDS
    if _in(abs(u_min), lo, hi) and _in(abs(u_max), lo, hi):
        return None
    derived = "" if key == "turn_rate_limits" else f" (from {key} at {speed:g} m/s)"
    return (
        f"key {key!r}: turn-rate limits [{u_min:.4g}, {u_max:.4g}] rad/s{derived}: "
        f"each must be {lo:g} to {hi:g} {unit} in magnitude"
    )


def steps_problem(duration: float, dt: float) -> str | None:
    """The line for a run of more than MAX_STEPS steps (``duration`` and ``dt`` already > 0)."""
    if duration / dt <= MAX_STEPS:
        return None
    return (
        f"duration / dt = {duration:g} / {dt:g} = {duration / dt:.3g} steps: "
        f"at most {MAX_STEPS:,} (a longer dt or a shorter duration)"
    )


def run_length_problem(duration: float, dt: float) -> str | None:
    """--duration/--dt given on a command line, held to the same bounds as [sim]."""
    lo_d, hi_d, _ = SECTION_BOUNDS["sim"]["duration"]
    lo_dt, hi_dt, _ = SECTION_BOUNDS["sim"]["dt"]
    if not (math.isfinite(duration) and lo_d <= duration <= hi_d):
        return f"--duration must be in [{lo_d:g}, {hi_d:g}] s, got {duration:g}"
    if not (math.isfinite(dt) and lo_dt <= dt <= hi_dt and dt <= duration):
        return f"--dt must be in [{lo_dt:g}, {hi_dt:g}] s and <= --duration, got {dt:g}"
    return steps_problem(duration, dt)


def limits_depend_on_bad(bad_keys) -> bool:
    """Whether a vehicle's turn-rate limits cannot be derived (a key they need is out of bounds)."""
    return any(k in bad_keys for k in _VEHICLE_KEYS_FOR_LIMITS)


def _shown(value) -> str:
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_shown(x) for x in value) + "]"
    return f"{value:g}" if isinstance(value, float) else repr(value)
