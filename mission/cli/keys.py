"""`mission keys`: the CA, certificates and zenoh configs (mTLS + ACL) of a swarm's bus."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mission.errors import MissionError


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "keys",
        help="make a CA, per-aircraft and monitor certificates, and zenoh configs with mTLS + access control",
        description="Make, in DIR, a swarm CA, one router and one agent certificate per aircraft of SCENARIO, a "
        "monitor certificate, and self-contained zenoh configs: aircraft-N/router.json5 (mission bus "
        "--zenoh-config), aircraft-N/agent.json5 (mission start --zenoh-config), monitor/monitor.json5, plus a "
        "MAVLink signing passphrase per aircraft, and per aircraft an Ed25519 key (with its certificate from the CA) "
        "that signs its states end to end. Aircraft N may publish only under circumnav/<swarm>/N/, a "
        "monitor may only subscribe. Every file is created afresh (0600); an existing one is refused. "
        "See config/zenoh/README.md for deploying them.",
    )
    parser.add_argument("scenario", type=Path, help="scenario TOML file (its aircraft ids)")
    parser.add_argument("--out", required=True, type=Path, metavar="DIR", help="output directory (must not hold a CA)")
    parser.add_argument(
        "--host",
        action="append",
        default=[],
        metavar="ID=ADDR",
        help="address (IP or DNS name) aircraft ID's router is reached at, repeatable; it goes in the "
        "router certificate (localhost and 127.0.0.1 are always in it)",
    )
    parser.add_argument(
        "--swarm", default="default", help="swarm name the access rules are written for (default 'default')"
    )
    parser.add_argument("--days", type=int, default=365, help="certificate validity in days (default 365)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mission.bus.secure import make_deployment, parse_hosts
    from mission.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    hosts = parse_hosts(args.host)
    if args.days < 1:
        raise MissionError(f"--days must be >= 1, got {args.days}")
    if (args.out / "ca.pem").exists() or (args.out / "ca.key").exists():
        raise MissionError(f"{args.out} already holds a CA (ca.pem / ca.key); choose another --out or remove it")
    if args.out.exists() and not args.out.is_dir():
        raise MissionError(f"--out {args.out}: not a directory")
    d = make_deployment(scenario, args.out, hosts, swarm=args.swarm, days=args.days)  # BusError if a file exists
    print(
        f"mission keys: swarm {d.swarm!r}, aircraft {list(d.ids)}: CA {d.ca_path} (keep {d.out_dir / 'ca.key'} offline)"
    )
    for i in d.ids:
        where = hosts.get(i, "localhost only")
        print(f"  aircraft {i} ({where}): {d.host_dir(i)}/ (router.json5, agent.json5, mavlink-signing.key, "
              "state-signing.key, ca.pem, signers.pem)")  # fmt: skip
    print(f"  monitor: {d.monitor_dir}/ (monitor.json5, ca.pem, signers.pem)")
    return 0


if __name__ == "__main__":
    from mission.cli import run_one

    sys.exit(run_one("keys"))
