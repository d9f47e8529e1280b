"""`mission aircraft`: the JSBSim airframes the stack flies, how well, and why not the others."""

from __future__ import annotations

import argparse
import sys


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "aircraft",
        help="list the JSBSim airframes the stack can fly (trim range, bank held, accuracy) and why not the others",
        description="List the jsbsim wheel's airframes: for each one the stack flies, its trim speed range (m/s "
        "true airspeed at 600 m), the bank it holds, and the figures measured at the middle of its range (turn "
        "rate vs g*tan(phi)/V at 30° and at a 20°/35° asymmetric limit, bank error on the limit, altitude "
        "excursion, speed relative to bare JSBSim); for the others, one line why not. By default from the "
        "table shipped with the package (sim_bridge/airframes.json, made by `python -m sim_bridge.survey`); "
        "--probe measures again (slow: minutes for all, progress on stderr).",
    )
    p.add_argument("names", nargs="*", help="only these airframes")
    p.add_argument("--all", action="store_true", help="also list the refused ones (default: with --json only)")
    p.add_argument("--json", action="store_true", help="the table as JSON on stdout")
    p.add_argument("--probe", action="store_true", help="measure again instead of reading the shipped table")
    p.set_defaults(func=run)


def _rows(args) -> dict[str, dict]:
    from sim_bridge import airframes, survey
    from sim_bridge.errors import SimulatorError

    names = list(args.names)
    known = airframes.wheel_airframes()
    for n in names:
        if n not in known:
            raise SimulatorError(f"aircraft {n!r} is not in the jsbsim wheel's aircraft folder")
    if args.probe:
        out = {}
        for n in names or known:
            out[n] = survey.survey_one(n, lambda msg: print(msg, file=sys.stderr, flush=True))
        return out
    table = airframes.table()
    out = {}
    for n in names or known:
        if n in table:
            out[n] = table[n]
        else:  # a wheel newer than the table: the static check at least, no flight
            try:
                airframes.inspect(n)
                out[n] = {"flies": False, "reason": f"aircraft {n!r} is not in the surveyed table (try --probe)"}
            except SimulatorError as e:
                out[n] = {"flies": False, "reason": str(e)}
    return out


def _line(name: str, row: dict) -> str:
    lo, hi = row["trim_range_mps"]
    legs = row["legs"]
    return (
        f"{name:<8} {row['engine']:<9} {lo:>3g}..{hi:<3g} m/s  bank {row['bank_held_deg']:>2g}°  "
        f"at {row['cruise_mps']:g} m/s: turn rate {100 * legs['left30']['turn_rate_error']:+.1f}% (30°) "
        f"{100 * legs['right_limit']['turn_rate_error']:+.1f}% (+20° limit) "
        f"{100 * legs['left_limit']['turn_rate_error']:+.1f}% (-35° limit), "
        f"limit {max(abs(legs['right_limit']['bank_error_deg']), abs(legs['left_limit']['bank_error_deg'])):.2f}°, "
        f"alt ±{max(leg['alt_excursion_m'] for k, leg in legs.items() if k != 'left45'):.1f} m, "
        f"{row['speed_vs_bare']:.2f}x bare JSBSim"
    )


def run(args: argparse.Namespace) -> int:
    import json

    rows = _rows(args)
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    flies = {n: r for n, r in rows.items() if r.get("flies")}
    for n, r in flies.items():
        print(_line(n, r))
    refused = {n: r for n, r in rows.items() if not r.get("flies")}
    if args.all or args.names:
        for n, r in refused.items():
            print(f"{n:<8} refused: {r['reason']}")
    elif refused:
        print(f"({len(refused)} other airframes in the wheel are refused; `mission aircraft --all` says why)")
    if args.names and not flies:
        return 1
    return 0


if __name__ == "__main__":
    from mission.cli import run_one

    sys.exit(run_one("aircraft"))
