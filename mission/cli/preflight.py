"""`mission preflight`: go/no-go list of one aircraft's autopilot and bus; exit 1 on any no-go."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mission.cli._common import DEFAULT_PORT_BASE, add_aircraft_arguments, add_bus_arguments
from mission.errors import MissionError


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "preflight",
        help="go/no-go of one aircraft's autopilot (ours or a real ArduPlane) and the bus against its scenario",
        description="Connect to the aircraft's autopilot and print one line per item, each with what was found "
        "and what was expected: fixed-wing, ArduPilot firmware and version, system id, roll limit against the "
        "scenario's bank limits, the scenario speed inside AIRSPEED_MIN..AIRSPEED_MAX, GPS 3-D fix, home "
        "position, FS_LONG_* and FENCE_* as the scenario's [safety] asks, MAVLink signing, and the bus reachable "
        "without this id on it. Read-only: changes nothing on the aircraft. Exit 0 if all go, 1 on any no-go.",
    )
    add_arguments(parser)
    parser.set_defaults(func=run)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_aircraft_arguments(parser, "autopilot")
    add_bus_arguments(parser, "TLS, access control ...")
    parser.add_argument("--signing-key", metavar="FILE", type=Path, help="file holding the MAVLink signing passphrase")
    parser.add_argument(
        "--timeout", type=float, default=10.0, metavar="S", help="wall seconds to wait for a heartbeat (default 10)"
    )
    parser.add_argument("--json", metavar="PATH|-", help="write the list as JSON to PATH, or stdout with '-'")


def run(args: argparse.Namespace) -> int:
    from mission.bus import BusConfig
    from mission.cli._common import check_output_file, write_json
    from mission.cli.start import read_signing_key
    from mission.preflight.run import go, preflight, summary
    from mission.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    if args.id not in scenario.ids:
        raise MissionError(f"{scenario.source}: no vehicle with id {args.id} (ids: {list(scenario.ids)})")
    if not args.timeout > 0:
        raise MissionError("--timeout must be > 0")
    check_output_file(args.json)
    key = read_signing_key(args.signing_key) if args.signing_key is not None else None
    url = args.vehicle or f"udpout:127.0.0.1:{DEFAULT_PORT_BASE + args.id}"
    bus_config = BusConfig(swarm=args.swarm, connect=tuple(args.bus), zenoh_config=args.zenoh_config)
    checks = preflight(scenario, args.id, url, key=key, bus_config=bus_config, heartbeat_timeout_s=args.timeout)
    ok = go(checks)
    if args.json:
        write_json(
            {
                "scenario": scenario.name,
                "id": args.id,
                "vehicle": url,
                "go": ok,
                "checks": [c.as_dict() for c in checks],
            },
            args.json,
        )
    if args.json != "-":
        for c in checks:
            print(c.line())
        print(summary(checks, args.id))
    return 0 if ok else 1


if __name__ == "__main__":
    from mission.cli import run_one

    sys.exit(run_one("preflight"))
