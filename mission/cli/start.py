"""`mission start`: one aircraft's agent (vehicle link + swarm bus + guidance).

A thin shell: the flags, then :mod:`mission.agent.startup` does the start-up and the flight.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path

from mission.agent.core import FORMATION_TIMEOUT_S, STALE_TIMEOUT_S
from mission.agent.safehold import HOLD_TIMEOUT_S
from mission.cli._common import DEFAULT_PORT_BASE, add_aircraft_arguments, add_bus_arguments, add_realtime_argument


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "start",
        help="one aircraft's agent: steer a vehicle over MAVLink, cooperate over the swarm bus",
        description="Connect to the vehicle (GUIDED, arm, speed, altitude), join the swarm bus, choose an "
        "out-neighbour under the scenario's graph rule from what is heard, and stream bank setpoints at the "
        "control rate. Writes <log-dir>/agent-N-K.jsonl and agent-N-K.tlog (K: this start, never overwritten). Stops on SIGINT/SIGTERM.",
    )
    add_arguments(parser)
    parser.set_defaults(func=run)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_aircraft_arguments(parser, "vehicle")
    add_bus_arguments(parser, "TLS, user/password, access control, lease")
    parser.add_argument(
        "--log-dir",
        type=Path,
        default=Path("logs"),
        metavar="DIR",
        help="where agent-N-K.jsonl and agent-N-K.tlog go, K = 1, 2, ... per start (default ./logs)",
    )
    parser.add_argument(
        "--stale-timeout",
        type=float,
        default=STALE_TIMEOUT_S,
        metavar="S",
        help=f"drop an out-neighbour not heard for S vehicle seconds (default {STALE_TIMEOUT_S:g})",
    )
    parser.add_argument(
        "--hold-timeout",
        type=float,
        default=HOLD_TIMEOUT_S,
        metavar="S",
        help="a follower without a valid out-neighbour orbits where it is; after S vehicle seconds of "
        "that it stops its setpoints and the autopilot flies back to its GUIDED target (the agent's "
        f"DO_REPOSITION: its orbit about the target) and loiters there (default {HOLD_TIMEOUT_S:g})",
    )
    parser.add_argument(
        "--formation-timeout",
        type=float,
        default=FORMATION_TIMEOUT_S,
        metavar="S",
        help="choose a neighbour after S vehicle seconds even if not every aircraft of the "
        f"scenario has been heard (default {FORMATION_TIMEOUT_S:g})",
    )
    parser.add_argument(
        "--wait-for-swarm",
        type=float,
        metavar="S",
        help="take control (GUIDED, arm) only once every aircraft of the scenario is on the bus, "
        "waiting at most S wall seconds (mission swarm uses this so all start together)",
    )
    parser.add_argument(
        "--signing-key",
        type=Path,
        metavar="FILE",
        help="MAVLink 2 signing: FILE holds a passphrase, the secret is its SHA-256 (MAVProxy's `signing "
        "setup`); the vehicle must use the same. Default: unsigned",
    )
    parser.add_argument(
        "--skip-preflight",
        action="store_true",
        help="fly without the go/no-go checks of `mission preflight` (said loudly; for simulations and tests)",
    )
    parser.add_argument(
        "--connect-timeout",
        type=float,
        default=10.0,
        metavar="S",
        help="wall seconds to wait for the vehicle's heartbeat (default 10)",
    )
    add_realtime_argument(parser, "the agent (control loop, bus and link threads; taken once armed)")


def run(args: argparse.Namespace) -> int:
    """Parse -> :mod:`mission.agent.startup` -> exit code (errors: ``mission.cli.main`` makes them one line)."""
    from mission.agent.startup import Console, StartOptions, prepare, run_agent

    options = StartOptions(
        scenario_path=args.scenario,
        aircraft_id=args.id,
        vehicle_url=args.vehicle or f"udpout:127.0.0.1:{DEFAULT_PORT_BASE + args.id}",
        swarm=args.swarm,
        bus_connect=tuple(args.bus),
        zenoh_config=args.zenoh_config,
        log_dir=args.log_dir,
        stale_timeout_s=args.stale_timeout,
        formation_timeout_s=args.formation_timeout,
        hold_timeout_s=args.hold_timeout,
        connect_timeout_s=args.connect_timeout,
        wait_for_swarm_s=args.wait_for_swarm,
        signing_key_file=args.signing_key,
        skip_preflight=args.skip_preflight,
        rt_priority=args.rt_priority,
    )
    console = Console(
        out=lambda line: print(line, flush=True), err=lambda line: print(line, file=sys.stderr, flush=True)
    )
    prepared = prepare(options, console)
    # SIGINT/SIGTERM stop the flight only from here on: before, they interrupt the start-up at once.
    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        run_agent(options, prepared, stop, console)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0


def read_signing_key(path: Path) -> bytes:
    """The 32-byte MAVLink signing secret from a passphrase file (SHA-256 of it, as MAVProxy's
    `signing setup`; docs/reference/mavlink.md), the same function the vehicle uses; one clear line if unusable."""
    from vehicles.signing import read_key_file

    return read_key_file(path)


if __name__ == "__main__":
    from mission.cli import run_one

    sys.exit(run_one("start"))
