"""Survey the jsbsim wheel's airframes: which the stack flies, at what speeds, how well.

``python -m sim_bridge.survey [NAMES...] [--out PATH]`` writes the table that ``mission
aircraft`` lists and the backend checks a scenario against (``sim_bridge/airframes.json``).
Per airframe: the static check (:func:`sim_bridge.airframes.inspect`), the trim range on
:data:`sim_bridge.airframes.PROBE_SPEEDS_MPS` at 600 m, and an accuracy flight at the middle of
that range (:func:`accuracy_flight`): the three figures of issue 12 at a 30° left bank, the
damaged right limit (20°) and the left limit (35°), then a 45° bank as "the bank it holds".
Slow (a failing trim takes JSBSim up to ~20 s per speed): run it offline, ship the table.
"""

import argparse
import json
import math
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

from vehicles.backend import InitialState
from vehicles.limits import G_MPS2

from . import airframes
from .airframes import TABLE_PATH
from .errors import SimulatorError
from .identify import identify_cached
from .tuning import describe, gains_from_response

ALT_M, TERRAIN_M = 600.0, 500.0
LEG_S, TAIL_S = 30.0, 12.0
LEFT_LIMIT_DEG, RIGHT_LIMIT_DEG, WIDE_LIMIT_DEG = 35.0, 20.0, 45.0
# The figures every listed airframe meets (issue 12): turn rate vs g*tan(phi)/V, bank on a
# limit, altitude excursion through the roll and the turn.
RATE_TOL, BANK_TOL_DEG, ALT_TOL_M = 0.02, 0.5, 3.0


def _initial(tas_mps: float) -> InitialState:
    return InitialState(
        lat_deg=47.4,
        lon_deg=8.5,
        alt_m=ALT_M,
        origin_alt_m=TERRAIN_M,
        yaw_rad=0.0,
        airspeed_mps=tas_mps,
        bank_left_limit_rad=math.radians(LEFT_LIMIT_DEG),
        bank_right_limit_rad=math.radians(RIGHT_LIMIT_DEG),
    )


def _heading_rate(states) -> float:
    turned = sum(math.remainder(b.yaw_rad - a.yaw_rad, 2.0 * math.pi) for a, b in zip(states, states[1:]))
    return turned / (states[-1].time_s - states[0].time_s)


def _leg(backend, bank_cmd_deg: float, bank_flown_deg: float, dt_s: float = 0.05) -> dict:
    backend.command_bank(math.radians(bank_cmd_deg))
    states = []
    for _ in range(int(round(LEG_S / dt_s))):
        backend.step(dt_s)
        states.append(backend.state())
    tail = [s for s in states if s.time_s >= states[-1].time_s - TAIL_S]
    v = statistics.fmean(s.airspeed_mps for s in tail)
    expected = G_MPS2 * math.tan(math.radians(bank_flown_deg)) / v
    return {
        "bank_deg": bank_flown_deg,
        "turn_rate_error": _heading_rate(tail) / expected - 1.0,
        "bank_error_deg": statistics.fmean(math.degrees(s.roll_rad) for s in tail) - bank_flown_deg,
        "alt_excursion_m": max(abs(s.alt_m - ALT_M) for s in states),
        "tas_mps": v,
    }


def passes(leg: dict) -> bool:
    return (
        abs(leg["turn_rate_error"]) <= RATE_TOL
        and abs(leg["bank_error_deg"]) <= BANK_TOL_DEG
        and leg["alt_excursion_m"] <= ALT_TOL_M
    )


def accuracy_flight(aircraft: str, tas_mps: float) -> dict:
    """Fly ``aircraft`` at ``tas_mps`` through the survey's legs; the figures per leg."""
    from .backend import JSBSimBackend

    with airframes.probing():
        b = JSBSimBackend(_initial(tas_mps), aircraft=aircraft)
    b.step(3.0)
    legs = {
        "left30": _leg(b, -30.0, -30.0),
        "right_limit": _leg(b, 50.0, RIGHT_LIMIT_DEG),
        "left_limit": _leg(b, -50.0, -LEFT_LIMIT_DEG),
    }
    b.set_bank_limits(math.radians(WIDE_LIMIT_DEG), math.radians(WIDE_LIMIT_DEG))
    legs["left45"] = _leg(b, -WIDE_LIMIT_DEG, -WIDE_LIMIT_DEG)
    return {"legs": legs, "sim_s": b.time_s}


def speed_vs_bare(aircraft: str, tas_mps: float, sim_s: float = 20.0, reps: int = 5) -> float:
    """Median over ``reps`` of (bare JSBSim CPU time) / (backend CPU time) for ``sim_s`` of a
    30° turn: the backend stepped 0.1 s at a time with a state read after each (as the
    endpoint does), bare JSBSim ``run()`` the same number of steps from the same trim. CPU
    time of this process, reps interleaved, so a loaded machine slows both sides alike."""
    from .backend import JSBSimBackend

    ratios = []
    for _ in range(reps):
        with airframes.probing():
            b = JSBSimBackend(_initial(tas_mps), aircraft=aircraft)
        b.command_bank(math.radians(-30.0))
        t0 = time.process_time()
        for _ in range(int(round(sim_s / 0.1))):
            b.step(0.1)
            b.state()
        ours = time.process_time() - t0
        fdm = b.fdm  # same model, re-trimmed: bare run() from the same state
        airframes.trims(fdm, tas_mps, ALT_M, TERRAIN_M)
        run = fdm.run
        t0 = time.process_time()
        for _ in range(int(round(sim_s * 120.0))):
            run()
        ratios.append((time.process_time() - t0) / ours)
    return statistics.median(ratios)


def survey_one(name: str, progress: Callable[[str], None] = lambda _: None) -> dict:
    """One row of the table: ``flies`` and ``reason`` (one line) or the measured figures."""
    try:
        af = airframes.inspect(name)
    except SimulatorError as e:
        return {"flies": False, "reason": str(e)}
    progress(f"{name}: trim range at {ALT_M:g} m ...")
    rng = airframes.trim_range(name, ALT_M, TERRAIN_M)
    if rng is None:
        return {"flies": False, "reason": f"aircraft {name!r} trims at no speed of 16..80 m/s at {ALT_M:g} m"}
    lo, hi = rng
    cruise = 2.0 * round((lo + hi) / 4.0)
    row = {"engine": af.engine, "trim_range_mps": [lo, hi], "cruise_mps": cruise}
    progress(f"{name}: trims {lo:g}..{hi:g} m/s; accuracy flight at {cruise:g} m/s ...")
    try:
        flight = accuracy_flight(name, cruise)
    except SimulatorError as e:
        return {**row, "flies": False, "reason": str(e)}
    legs = flight["legs"]
    row.update(flight)
    row["speed_vs_bare"] = speed_vs_bare(name, cruise)
    response = identify_cached(name, cruise, ALT_M, TERRAIN_M)
    row["response"] = response.to_dict()
    row["gains"] = describe(gains_from_response(response))
    failed = [k for k in ("left30", "right_limit", "left_limit") if not passes(legs[k])]
    if failed:
        worst = legs[failed[0]]
        row["flies"] = False
        row["reason"] = (
            f"aircraft {name!r} trims {lo:g}..{hi:g} m/s but at {cruise:g} m/s a {abs(worst['bank_deg']):g}° bank "
            f"misses: turn rate {100 * worst['turn_rate_error']:+.1f}%, bank {worst['bank_error_deg']:+.1f}°, "
            f"altitude ±{worst['alt_excursion_m']:.0f} m (need 2%, 0.5°, 3 m)"
        )
    else:
        row["flies"] = True
        row["bank_held_deg"] = WIDE_LIMIT_DEG if passes(legs["left45"]) else LEFT_LIMIT_DEG
    return row


def markdown(table: dict[str, dict]) -> str:
    """The README's table of the flown airframes, from a survey table."""
    lines = [
        "| airframe | trim range (m/s TAS) | bank held | flown at | turn rate vs g·tan(φ)/V: 30° / +20° limit / "
        "−35° limit | bank on the limit | altitude excursion | speed vs bare JSBSim |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, r in table.items():
        if not r.get("flies"):
            continue
        legs = r["legs"]
        rates = " / ".join(f"{100 * legs[k]['turn_rate_error']:+.1f}%" for k in ("left30", "right_limit", "left_limit"))
        bank = max(abs(legs[k]["bank_error_deg"]) for k in ("right_limit", "left_limit"))
        alt = max(legs[k]["alt_excursion_m"] for k in ("left30", "right_limit", "left_limit"))
        lo, hi = r["trim_range_mps"]
        lines.append(
            f"| {name} | {lo:g}–{hi:g} | {r['bank_held_deg']:g}° | {r['cruise_mps']:g} m/s | {rates} | {bank:.2f}° | "
            f"±{alt:.1f} m | {r['speed_vs_bare']:.2f}x |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m sim_bridge.survey", description=__doc__.splitlines()[0])
    p.add_argument("names", nargs="*", help="airframes (default: every one in the wheel)")
    p.add_argument("--out", type=Path, default=TABLE_PATH, help=f"table to write (default {TABLE_PATH})")
    p.add_argument("--markdown", action="store_true", help="print the README table from --out and exit")
    args = p.parse_args(argv)
    if args.markdown:
        print(markdown(json.loads(args.out.read_text())["airframes"]))
        return 0
    names = args.names or list(airframes.wheel_airframes())
    table = {}
    if args.out.exists() and args.names:  # re-measure some, keep the rest
        table = json.loads(args.out.read_text()).get("airframes", {})
    for name in names:
        table[name] = survey_one(name, lambda msg: print(msg, file=sys.stderr, flush=True))
        print(f"{name}: {'flies' if table[name]['flies'] else table[name]['reason']}", file=sys.stderr, flush=True)
    import jsbsim

    doc = {"jsbsim": jsbsim.__version__, "alt_m": ALT_M, "airframes": dict(sorted(table.items()))}
    args.out.write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
