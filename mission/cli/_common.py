"""Small helpers shared by sub-commands: JSON output, progress on a terminal."""

import argparse
import json
import math
import os
import sys
from pathlib import Path

from mission.errors import MissionError
from mission.scenario.bounds import run_length_problem

# Local MAVLink ports: `mission vehicle` listens on udpin:127.0.0.1:<base + id> by default and
# `mission start` sends to udpout:127.0.0.1:<base + id>.
DEFAULT_PORT_BASE = 14560


def add_aircraft_arguments(parser: argparse.ArgumentParser, vehicle_help: str) -> None:
    """--scenario, --id and --vehicle: which aircraft of which scenario, on which MAVLink link."""
    parser.add_argument("--scenario", required=True, type=Path, metavar="S", help="scenario TOML file")
    parser.add_argument("--id", required=True, type=int, metavar="N", help="aircraft id (= MAVLink system id)")
    parser.add_argument(
        "--vehicle",
        metavar="URL",
        help=f"MAVLink URL of the {vehicle_help}: udpin:/udpout:/tcp:HOST:PORT, or a serial port as "
        f"serial:DEVICE:BAUD or DEVICE,BAUD (/dev/ttyAMA0,921600) (default udpout:127.0.0.1:{DEFAULT_PORT_BASE}+N, "
        "where `mission vehicle` listens by default)",
    )


def add_bus_arguments(parser: argparse.ArgumentParser, config_help: str) -> None:
    """--bus, --zenoh-config and --swarm: how to reach the swarm bus and which swarm on it."""
    parser.add_argument(
        "--bus",
        metavar="ENDPOINT",
        action="append",
        default=[],
        help="zenoh endpoint to connect to, repeatable (default: the config file's, else tcp/127.0.0.1:7447)",
    )
    parser.add_argument("--zenoh-config", metavar="FILE", type=Path, help=f"zenoh json5 config ({config_help})")
    parser.add_argument(
        "--swarm", default="default", help="swarm name: the key space circumnav/<swarm>/ (default 'default')"
    )


def add_realtime_argument(parser: argparse.ArgumentParser, what: str) -> None:
    """--rt-priority N: SCHED_FIFO for the whole process (mission.realtime)."""
    parser.add_argument(
        "--rt-priority",
        type=int,
        metavar="N",
        help=f"run {what} under real-time scheduling, SCHED_FIFO at priority N (1-99; ArduPilot's Linux main "
        "loop uses 12), so other work on its cores cannot time-slice it; needs root, CAP_SYS_NICE or "
        "`ulimit -r N`. Default: the normal scheduler",
    )


def run_length(scenario, duration: float | None, dt: float | None) -> tuple[float, float]:
    """--duration/--dt, else the scenario's [sim] values; refused unless 0 < dt <= duration, finite."""
    duration = scenario.sim.duration_s if duration is None else duration
    dt = scenario.sim.dt_s if dt is None else dt
    if not (math.isfinite(duration) and math.isfinite(dt) and duration > 0 and 0 < dt <= duration):
        raise MissionError("need --duration > 0 and 0 < --dt <= duration")
    if problem := run_length_problem(duration, dt):  # the bounds of [sim] (docs/reference/scenario.md)
        raise MissionError(problem)
    return duration, dt


def announce_gains(plan, command: str) -> None:
    """Say on stderr which gains ``plan`` flies when the scenario did not give them all:
    the certified uniform pair the stack picked, and each follower's own pair."""
    if plan.gains_source == "certified":
        print(
            f"mission {command}: gains not in the scenario: using certified C1 = {plan.c1:g}, C2 = {plan.c2:g}",
            file=sys.stderr,
        )
    if plan.vehicle_gains:
        own = ", ".join(f"{vid} ({a:g}, {b:g})" for vid, a, b, _ in plan.vehicle_gains)
        print(f"mission {command}: followers' own gains (C1, C2): {own}", file=sys.stderr)


def check_output_file(target: str | None, flag: str = "--json") -> None:
    """Refuse an unwritable --json PATH before any work is done ('-' is stdout)."""
    if not target or target == "-":
        return
    parent = Path(target).resolve().parent
    if not parent.is_dir():
        raise MissionError(f"{flag} {target}: directory {parent} does not exist")
    if Path(target).is_dir() or not os.access(parent, os.W_OK):
        raise MissionError(f"{flag} {target}: cannot write there")


def prepare_output_dir(target: str | None) -> None:
    """Create --plot/--log-dir DIR up front, so a bad path fails before a long run, not after."""
    if not target:
        return
    try:
        Path(target).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise MissionError(f"cannot create directory {target}: {exc.strerror}") from None
    if not os.access(target, os.W_OK):
        raise MissionError(f"cannot write into directory {target}")


def write_json(obj, target: str) -> None:
    text = json.dumps(obj, indent=2)
    if target == "-":
        sys.stdout.write(text + "\n")
    else:
        with open(target, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")


class Progress:
    """A one-line progress bar on stderr, shown only when stderr is a terminal."""

    def __init__(self, label: str, enabled: bool | None = None):
        self.label = label
        self.enabled = sys.stderr.isatty() if enabled is None else enabled

    def __call__(self, fraction: float) -> None:
        if self.enabled:
            bar = "#" * int(30 * fraction)
            sys.stderr.write(f"\r{self.label} [{bar:<30}] {100 * fraction:5.1f}%")
            sys.stderr.flush()

    def done(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")


def result_line(summary: dict) -> str:
    """One human line for a summary JSON: did every aircraft converge, and if not, which did not.

    `mission sim` and `mission swarm` print it on stderr and exit 1 when it says NOT.
    """
    vehicles = summary.get("vehicles", [])
    done = [v for v in vehicles if v.get("converged")]
    wind = summary.get("wind")
    if wind is None:
        head = f"{len(done)}/{len(vehicles)} aircraft within 1% of their radius"
    else:  # judged on the settle window's lap means (docs/reference/summary.md#convergence)
        head = f"{len(done)}/{len(vehicles)} aircraft encircling within {100 * wind['band']:g}% of their radius (lap means)"
    if summary.get("converged") and vehicles:
        last = max((v["t_converged"] or 0.0) for v in vehicles)
        return f"converged: {head} by t={last:.0f} s"
    missing = [v for v in vehicles if not v.get("converged")]
    details = []
    for v in missing[:3]:
        r, e = v.get("radius_final"), v.get("radius_expected")
        if r is None or e is None:
            details.append(f"aircraft {v['id']} has no expected orbit")
        elif wind is not None and not v.get("encircles"):
            details.append(f"aircraft {v['id']} does not encircle the target")
        elif wind is not None and v.get("lap_distance_error_max") is not None:
            off = 100 * v["lap_distance_error_max"]
            details.append(f"aircraft {v['id']}'s lap means are out of the band (distance {off:.1f}% off {e:.1f} m)")
        else:
            details.append(f"aircraft {v['id']} ends {r:.1f} m from the target, expected {e:.1f} m")
    more = f" and {len(missing) - 3} more" if len(missing) > 3 else ""
    return f"NOT converged: {head}; " + ", ".join(details) + more
