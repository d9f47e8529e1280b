"""`python -m mission.swarm.vehicle`: `mission vehicle` whose simulated clock stands still until
the vehicle is armed (like a SITL aircraft waiting on the ground).

A thin adapter over :func:`mission.cli.vehicle.build_endpoint` for `mission swarm`: every
aircraft then starts its flight at its scenario initial state when its agent takes control, so
the swarm starts from the same state as `mission sim` (the graph is chosen from the same
positions). Heartbeats and command handling run while held; physics and telemetry streams do not.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading

from mission.errors import MissionError


class HeldClock:
    """A ``vehicles.clock.ScaledClock`` look-alike at 0 until ``released()`` first returns True."""

    def __init__(self, clock, released):
        self._clock = clock
        self._released = released
        self._offset_s: float | None = None
        self.time_scale = clock.time_scale

    def now_s(self) -> float:
        if self._offset_s is None:
            if not self._released():
                return 0.0
            self._offset_s = self._clock.now_s()
        return self._clock.now_s() - self._offset_s

    def wall_delay_s(self, sim_time_s: float) -> float:
        return (sim_time_s - self.now_s()) / self.time_scale

    def slip(self, sim_s: float) -> None:
        self._clock.slip(sim_s)

    def restart(self) -> None:
        if hasattr(self._clock, "restart"):
            self._clock.restart()


def main(argv: list[str] | None = None) -> int:
    from mission.cli.vehicle import add_arguments, build_endpoint

    parser = argparse.ArgumentParser(prog="mission swarm vehicle")
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        endpoint, scenario = build_endpoint(args)
    except MissionError as exc:
        print(f"mission vehicle: error: {exc}", file=sys.stderr)
        return 2
    endpoint.clock = HeldClock(endpoint.clock, lambda: endpoint.armed)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    print(f"mission vehicle: system {args.id} ({args.backend}, {scenario.name}) on {', '.join(endpoint.addresses)}"
          f", time scale {args.time_scale:g}, held until armed", flush=True)
    endpoint.run(stop)
    stats = endpoint.stats()
    summary = " ".join(f"{k}={v}" for k, v in stats.items() if v and k != "sim_time_s")
    print(f"mission vehicle: system {args.id} stopped at t={stats['sim_time_s']:.1f} s {summary}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
