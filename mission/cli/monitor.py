"""`mission monitor`: a live web page of the swarm, served from a read-only bus subscriber."""

from __future__ import annotations

import argparse
import asyncio
import signal
import sys
from pathlib import Path

from mission.cli._common import add_bus_arguments
from mission.errors import MissionError

DEFAULT_PORT = 8080
DEFAULT_STALE_S = 1.5  # the agents' own stale-neighbour timeout (docs/reference/scenario.md)


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "monitor",
        help="live web page of the swarm (read-only bus subscriber)",
        description="Subscribe to the swarm bus (never publishes: a monitor credential that may only subscribe "
        "is enough) and serve a live page: the vehicle clock and UTC; positions and trails in ENU metres, "
        "a colour and label per aircraft, the target, home, the fence, leaders' orbits, followers' expected "
        "radii and out-neighbour edges, with zoom, pan and fit; a table (mode, altitude, airspeed, radius, "
        "turn rate) with alerts (stale, failsafe, pilot override, fence, separation, lost neighbour, no path, "
        "off radius: thresholds in mission/monitor/alerts.py); and an event log "
        "(the agents' events and STATUSTEXT from the bus, and what the monitor sees change). Prints the "
        "page's URL on stdout when it listens. Stops on SIGINT/SIGTERM.",
    )
    add_bus_arguments(parser, "e.g. the monitor's from `mission keys` when the bus is secured")
    parser.add_argument(
        "--scenario",
        type=Path,
        metavar="S",
        help="scenario TOML: target, planned orbits, expected radii and fence from it "
        "(default: estimated from the messages)",
    )
    parser.add_argument(
        "--port", type=int, default=DEFAULT_PORT, help=f"HTTP port (default {DEFAULT_PORT}; 0: any free)"
    )
    parser.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to serve on (default 127.0.0.1; 0.0.0.0 to let other machines open the page)",
    )
    parser.add_argument(
        "--stale-after",
        type=float,
        default=DEFAULT_STALE_S,
        metavar="S",
        help=f"wall seconds without a state before a row is marked stale (default {DEFAULT_STALE_S:g})",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mission.bus import BusConfig, session_config
    from mission.monitor.feed import SwarmFeed
    from mission.monitor.server import serve
    from mission.monitor.view import facts_from_plan

    if not 0 <= args.port <= 65535:
        raise MissionError(f"--port must be in 0..65535, got {args.port}")
    if not args.stale_after > 0:
        raise MissionError(f"--stale-after must be > 0, got {args.stale_after:g}")
    facts = None
    if args.scenario is not None:
        from mission.plan import build_plan
        from mission.scenario import load_scenario

        facts = facts_from_plan(build_plan(load_scenario(args.scenario)))
    config = BusConfig(swarm=args.swarm, connect=tuple(args.bus), zenoh_config=args.zenoh_config)
    session_config(config)  # a bad config file is the user's mistake: say so now, do not retry it
    where = ", ".join(args.bus) or "the configured endpoint"

    def ready(url: str) -> None:
        print(f"mission monitor: {url} (swarm {args.swarm!r} on {where})", flush=True)

    async def main(feed: SwarmFeed) -> None:
        stop = asyncio.Event()
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(sig, stop.set)
        await serve(feed, args.host, args.port, stop, ready)

    with SwarmFeed(config, facts, args.stale_after) as feed:
        asyncio.run(main(feed))
    return 0


if __name__ == "__main__":
    from mission.cli import run_one

    sys.exit(run_one("monitor"))
