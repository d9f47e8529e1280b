"""`mission vehicle`: one simulated aircraft behind an ArduPlane-flavoured MAVLink endpoint."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path

from mission.cli._common import DEFAULT_PORT_BASE, add_realtime_argument
from mission.errors import MissionError
from vehicles.registry import MOCK_ROLL_RATE_DPS as DEFAULT_ROLL_RATE_DPS
from vehicles.registry import backend_names


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "vehicle",
        help="one simulated aircraft behind a MAVLink endpoint (mock or JSBSim)",
        description="Start one aircraft of SCENARIO at its initial state behind an ArduPlane-flavoured MAVLink "
        "endpoint (docs/reference/mavlink.md). Prints one line saying where it listens; stops on SIGINT/SIGTERM.",
    )
    add_arguments(parser)
    parser.set_defaults(func=run)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", required=True, type=Path, metavar="S", help="scenario TOML file")
    parser.add_argument(
        "--id",
        required=True,
        type=int,
        action="append",
        metavar="N",
        help="vehicle id (also the MAVLink system id); repeat it to serve several mock vehicles from one "
        "process and thread (one readiness line each; each needs its own port, e.g. --mavlink udpin:HOST:0)",
    )
    parser.add_argument("--backend", default="mock", choices=backend_names(), help="physics backend (default mock)")
    parser.add_argument(
        "--mavlink",
        metavar="URL",
        action="append",
        default=[],
        help="MAVLink endpoint, repeatable for several links (e.g. agent and ground station): udpin:HOST:PORT, "
        "udpout:HOST:PORT (stream to a ground station, e.g. udpout:127.0.0.1:14550), tcpin:HOST:PORT, "
        "a serial port serial:DEVICE:BAUD or DEVICE,BAUD. "
        f"Port 0 picks a free one. Default udpin:127.0.0.1:{DEFAULT_PORT_BASE}+N",
    )
    parser.add_argument("--time-scale", type=float, default=1.0, metavar="K", help="simulated seconds per wall second")
    parser.add_argument(
        "--signing-key",
        type=Path,
        metavar="FILE",
        help="MAVLink 2 signing on: FILE holds a passphrase, the secret is its SHA-256 (as MAVProxy's "
        "`signing setup PASSPHRASE`); then only signed messages command, steer or set parameters",
    )
    # The old name of --signing-key FILE, kept so existing scripts still work.
    parser.add_argument("--signing-key-file", type=Path, dest="signing_key", help=argparse.SUPPRESS)
    parser.add_argument(
        "--tlog-dir",
        type=Path,
        metavar="DIR",
        help="write the vehicle's own .tlog of every frame received and sent to DIR, a new numbered file per "
        "start (default ~/.local/state/circumnav/tlogs, or $XDG_STATE_HOME/circumnav/tlogs)",
    )
    parser.add_argument("--no-tlog", action="store_true", help="do not write a .tlog")
    parser.add_argument(
        "--control-stdin",
        action="store_true",
        help="read fault lines on stdin: 'rc ID lost' / 'rc ID ok' (the emulated RC receiver link)",
    )
    parser.add_argument("--physics-hz", type=float, default=50.0, help="physics rate in simulated Hz (default 50)")
    parser.add_argument(
        "--roll-rate",
        type=float,
        default=DEFAULT_ROLL_RATE_DPS,
        metavar="DEG_S",
        help=f"mock: roll-rate limit in deg/s (default {DEFAULT_ROLL_RATE_DPS:g}; the paper's toy cases need ~1000)",
    )
    parser.add_argument(
        "--wind",
        type=float,
        nargs=2,
        default=None,
        metavar=("NORTH", "EAST"),
        help="steady wind the air mass moves with, m/s north and east (default: the scenario's [wind], else calm)",
    )
    parser.add_argument(
        "--initial-mode", default=None, help="mode at start (default FBWA on arduplane, STABILIZED on px4: wings level)"
    )
    parser.add_argument("--loiter-radius", type=float, default=60.0, metavar="M", help="WP_LOITER_RAD (default 60 m)")
    _add_autopilot_arguments(parser)
    parser.add_argument(
        "--hold-until-armed",
        action="store_true",
        help="simulated clock and physics stand still at the scenario state until the first ARM "
        "(like SITL on the ground; heartbeats, commands and telemetry carry on)",
    )
    add_realtime_argument(parser, "the vehicle process (an autopilot runs its loop real-time)")


def _add_autopilot_arguments(parser: argparse.ArgumentParser) -> None:
    """Which autopilot the vehicle behaves as, and how strictly."""
    parser.add_argument(
        "--profile",
        choices=("arduplane", "strict"),
        default="arduplane",
        help="arduplane (default): ArduPlane 4.6 plus our CN_* extension parameters; strict: ArduPlane's "
        "parameters only, as a real ArduPlane (see docs/reference/arduplane.md)",
    )
    parser.add_argument(
        "--autopilot",
        choices=("arduplane", "px4"),
        default=None,
        help="the autopilot the vehicle behaves as (default: the scenario's per-vehicle 'autopilot', "
        "else arduplane; see docs/reference/px4.md)",
    )


def build_endpoint(args: argparse.Namespace, vehicle_id: int | None = None):
    """The endpoint of vehicle ``vehicle_id`` (default: the first ``--id``) described by ``args``
    (without serving it)."""
    from mission.scenario import load_scenario
    from vehicles.autopilots import DEFAULT_INITIAL_MODE, make_endpoint, mode_names
    from vehicles.registry import make_backend
    from vehicles.scenario_init import initial_state
    from vehicles.signing import read_key_file
    from vehicles.tlog import default_dir

    if not args.time_scale > 0:
        raise MissionError(f"--time-scale must be > 0, got {args.time_scale:g}")
    if not args.physics_hz > 0:
        raise MissionError(f"--physics-hz must be > 0, got {args.physics_hz:g}")
    ids = args.id if isinstance(args.id, list) else [args.id]
    vid = ids[0] if vehicle_id is None else vehicle_id
    scenario = load_scenario(args.scenario)
    if vid not in scenario.ids:
        initial_state(
            scenario, vid, None if args.wind is None else tuple(args.wind)
        )  # its error names the ids the scenario has
    autopilot = getattr(args, "autopilot", None) or scenario.vehicle(vid).autopilot
    initial_mode = (args.initial_mode or DEFAULT_INITIAL_MODE[autopilot]).upper()
    if initial_mode not in mode_names(autopilot):
        raise MissionError(
            f"--initial-mode {args.initial_mode!r}: a {autopilot} vehicle has {', '.join(mode_names(autopilot))}"
        )
    if autopilot == "px4" and args.profile == "strict":
        raise MissionError("--profile strict is ArduPlane's; a px4 vehicle has PX4's parameters only")
    initial = initial_state(scenario, vid, None if args.wind is None else tuple(args.wind))
    key = read_key_file(args.signing_key) if args.signing_key is not None else None
    opts = {"roll_rate_dps": args.roll_rate} if args.backend == "mock" else {}
    if args.backend == "jsbsim":
        opts["aircraft"] = scenario.vehicle(vid).aircraft
    backend = make_backend(args.backend, initial, **opts)
    origin = scenario.world.origin
    urls = args.mavlink or [f"udpin:127.0.0.1:{DEFAULT_PORT_BASE + vid}"]
    return make_endpoint(
        autopilot,
        backend,
        system_id=vid,
        urls=urls,
        home=(origin.lat_deg, origin.lon_deg, origin.alt_m),
        time_scale=args.time_scale,
        physics_hz=args.physics_hz,
        signing_key=key,
        initial_mode=initial_mode,
        loiter_radius_m=args.loiter_radius,
        hold_until_armed=args.hold_until_armed,
        initial_params=safety_params(scenario, vid, autopilot),
        profile=args.profile,
        tlog_dir=None if args.no_tlog else (args.tlog_dir or default_dir()),
    ), scenario


def safety_params(scenario, vehicle_id: int, autopilot: str = "arduplane") -> dict[str, float]:
    """The vehicle's initial ArduPlane parameters from the scenario's ``[safety]`` (none without
    it: ArduPlane's defaults); the mapping is :func:`vehicles.arduplane.scenario_params`
    (a px4 vehicle's is :func:`vehicles.px4.scenario.scenario_params`)."""
    from vehicles.arduplane import scenario_params

    if autopilot == "px4":
        from vehicles.px4.scenario import scenario_params

    return scenario_params(scenario, vehicle_id)


def _check_shared_process(args: argparse.Namespace) -> None:
    """Several vehicles in one process: distinct ids, mock physics, and no fixed port they would share."""
    if len(set(args.id)) != len(args.id):
        raise MissionError(f"--id: each vehicle once (got {', '.join(map(str, args.id))})")
    if args.backend != "mock":
        raise MissionError("several --id in one process: only mock vehicles share a process (JSBSim needs a core each)")
    fixed = [u for u in args.mavlink if u.rsplit(":", 1)[-1] != "0"]
    if fixed:
        raise MissionError(
            f"several --id in one process: --mavlink {fixed[0]} would be shared; use port 0 (each vehicle its own) "
            f"or no --mavlink (udpin:127.0.0.1:{DEFAULT_PORT_BASE}+N)"
        )


def run(args: argparse.Namespace) -> int:
    from mission.realtime import run_realtime
    from vehicles.endpoint import serve_many

    if args.rt_priority is not None:  # first: threads started from here on inherit it
        run_realtime(args.rt_priority)
    if len(args.id) > 1:
        _check_shared_process(args)
    built = [build_endpoint(args, vid) for vid in args.id]
    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)}
    if args.control_stdin:
        from mission.faults.vehicle_control import serve

        serve(sys.stdin, {endpoint.system_id: endpoint for endpoint, _ in built}, stop)
    try:
        for endpoint, scenario in built:
            signed = ", signed" if endpoint.signing_key else ""
            held = ", held until armed" if endpoint.held else ""
            fence = ", fence on" if endpoint.params["FENCE_ENABLE"] == 1 else ""
            tlog = f", tlog {endpoint.tlog.path}" if endpoint.tlog is not None else ""
            profile = "" if endpoint.profile == "arduplane" else f", {endpoint.profile} profile"
            print(
                f"mission vehicle: system {endpoint.system_id} ({args.backend}, {scenario.name}{profile}) on "
                f"{', '.join(endpoint.addresses)}, time scale {args.time_scale:g}{signed}{held}{fence}{tlog}",
                flush=True,
            )
        if len(built) == 1:
            built[0][0].run(stop)
        else:
            serve_many([endpoint for endpoint, _ in built], stop)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    for endpoint, _ in built:
        stats = endpoint.stats()
        summary = " ".join(f"{k}={v}" for k, v in stats.items() if v and k != "sim_time_s")
        print(
            f"mission vehicle: system {endpoint.system_id} stopped at t={stats['sim_time_s']:.1f} s {summary}",
            file=sys.stderr,
            flush=True,
        )
    return 0


if __name__ == "__main__":
    from mission.cli import run_one

    sys.exit(run_one("vehicle"))
