"""A stand-in aircraft for the bus tests: joins the bus and publishes its state until signalled.

`python -m tests.bus.agent_proc --bus ENDPOINT --swarm S --id N [--rate HZ]`
"""

from __future__ import annotations

import argparse
import signal
import threading

from mission.bus import BusConfig, SwarmBus
from tests.bus.helpers import leader


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--bus", required=True)
    parser.add_argument("--swarm", required=True)
    parser.add_argument("--id", type=int, required=True)
    parser.add_argument("--rate", type=float, default=50.0)
    args = parser.parse_args()
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    with SwarmBus(BusConfig(swarm=args.swarm, connect=(args.bus,)), own_id=args.id) as bus:
        t = 0.0
        while not stop.wait(1.0 / args.rate):
            t += 1.0 / args.rate
            bus.publish_state(leader(args.id, time_s=t))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
