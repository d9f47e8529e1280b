"""``python -m mission.linkemu``: the relay as its own process (so a busy orchestrator never
delays a datagram). Routes come as JSON on the command line; it prints one line
``linkemu: ready [port, ...]`` and then obeys ``cut ID`` / ``heal ID`` lines on stdin; it ends on
SIGTERM or when stdin closes, printing its counters to stderr."""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading

from mission.linkemu.relay import Relay, RelayThread, Route
from mission.linkemu.spec import parse_link_spec


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m mission.linkemu")
    ap.add_argument("--link", required=True)
    ap.add_argument("--time-scale", type=float, default=1.0)
    ap.add_argument("--seed", type=int)
    ap.add_argument(
        "--routes", required=True, help='JSON [{"pair": [a, b], "proto": "udp", "listen": H, "target": [H, P]}]'
    )
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    routes = [
        Route(tuple(r["pair"]), r["proto"], r["listen"], (r["target"][0], int(r["target"][1])))
        for r in json.loads(args.routes)
    ]
    relay = Relay(routes, parse_link_spec(args.link), args.time_scale, args.seed)
    runner = RelayThread(relay)
    ports = runner.start()
    print(f"linkemu: ready {json.dumps(ports)}", flush=True)
    done = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: done.set())

    def read_commands() -> None:
        for line in sys.stdin:
            word, _, arg = line.strip().partition(" ")
            if word in ("cut", "heal") and arg.strip().isdigit():
                runner.call(getattr(relay, word), int(arg))
        done.set()

    threading.Thread(target=read_commands, daemon=True).start()
    try:
        while not done.wait(0.5):
            pass
    except KeyboardInterrupt:
        pass
    runner.stop()
    print(f"linkemu: {json.dumps(relay.counters())}", file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
