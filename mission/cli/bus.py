"""`mission bus`: a zenoh router in this process (no zenohd needed): one per aircraft host, its agent's
clients connect to it, and it connects to the other hosts' routers (``--peer-router``)."""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import time
from pathlib import Path

import zenoh

from mission.bus.config import DEFAULT_ENDPOINT, router_config, zenoh_error_text
from mission.errors import BusError


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "bus",
        help="run a zenoh router for the swarm bus in this process",
        description="Run a zenoh router (mode router) that aircraft sessions connect to in client mode. "
        "Security (mutual TLS, access control) comes from --zenoh-config (a router config of `mission keys`); "
        "without both it refuses to run unless --insecure. Stops on SIGINT/SIGTERM.",
    )
    parser.add_argument(
        "--listen",
        metavar="ENDPOINT",
        action="append",
        default=[],
        help=f"zenoh endpoint to listen on, repeatable (default: the config file's, else {DEFAULT_ENDPOINT}; "
        "use tcp/0.0.0.0:7447 to serve other machines)",
    )
    parser.add_argument(
        "--peer-router",
        metavar="ENDPOINT",
        action="append",
        default=[],
        help="another aircraft's router to connect to, repeatable (routers meshed: each host runs its own; "
        "adds to the config file's connect/endpoints)",
    )
    parser.add_argument("--zenoh-config", metavar="FILE", type=Path, help="zenoh json5 configuration file")
    add_security_arguments(parser, keys=False)
    parser.set_defaults(func=run)


def add_security_arguments(parser: argparse.ArgumentParser, keys: bool = True) -> None:
    """``--insecure`` (and, for a session, ``--bus-keys``): the bus is secure unless told otherwise."""
    what = "mutual TLS + access control" if not keys else "mutual TLS and signed state"
    parser.add_argument(
        "--insecure",
        action="store_true",
        help=f"run on an open bus (without {what}); refused otherwise, and said on every start",
    )
    if keys:
        parser.add_argument(
            "--bus-keys",
            type=Path,
            metavar="DIR",
            help="the swarm's trust directory from `mission keys` (ca.pem, signers.pem and, for an aircraft, "
            "its state-signing.key): states are signed and verified end to end (default: the --zenoh-config "
            "file's directory when it holds signers.pem)",
        )


def bus_security(args: argparse.Namespace, who: str, router: bool = False):
    """Check ``args``' bus security (refuse an open bus without --insecure, else warn once on
    stderr); returns the :class:`~mission.bus.security.BusSecurity`."""
    from mission.bus.security import inspect, require

    security = inspect(args.zenoh_config, getattr(args, "bus_keys", None))
    require(security, args.insecure, who, router, lambda line: print(line, file=sys.stderr, flush=True))
    return security


def run(args: argparse.Namespace) -> int:
    conf = router_config(tuple(args.listen), args.zenoh_config)
    bus_security(args, "mission bus", router=True)
    if args.peer_router:
        peers = json.loads(conf.get_json("connect/endpoints")) or []
        try:
            conf.insert_json5("connect/endpoints", json.dumps([*peers, *args.peer_router]))
        except zenoh.ZError as exc:
            raise BusError(f"--peer-router {' '.join(args.peer_router)}: {zenoh_error_text(exc)}") from None
    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        try:
            session = zenoh.open(conf)
        except zenoh.ZError as exc:
            raise BusError(f"cannot start router: {zenoh_error_text(exc)}") from None
        with session:
            listening = ", ".join(json.loads(conf.get_json("listen/endpoints")))
            peers = json.loads(conf.get_json("connect/endpoints")) or []
            meshed = f"; peer routers {', '.join(peers)}" if peers else ""
            # The monotonic stamp (one clock for every process on a host) lets `mission swarm` tell
            # when this router was back after a restart, whatever its own reading delay.
            print(
                f"mission bus: zenoh router {session.zid()} listening on {listening}{meshed} "
                f"[ready at monotonic {time.monotonic():.3f}]",
                flush=True,
            )
            # wait() with a timeout keeps the main thread responsive to signals on every platform.
            while not stop.wait(0.5):
                pass
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0


if __name__ == "__main__":
    from mission.cli import run_one

    sys.exit(run_one("bus"))
