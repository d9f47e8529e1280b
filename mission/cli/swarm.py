"""`mission swarm`: the whole swarm on this machine, then the summary JSON and the figures."""

from __future__ import annotations

import argparse
import importlib.resources
import signal
import sys
import tempfile
import time
from pathlib import Path

from mission.errors import MissionError
from mission.scenario.bounds import SECTION_BOUNDS
from vehicles.registry import backend_names

MAX_DURATION_S = SECTION_BOUNDS["sim"]["duration"][1]

DEFAULT_TIME_SCALE = 1.0  # docs/ARCHITECTURE.md#time: real time unless asked; the README runs the built-in one at 10x


def builtin_scenario_path() -> Path:
    """The packaged built-in scenario (``mission/scenario/builtin.toml``) as a file path."""
    return Path(str(importlib.resources.files("mission.scenario").joinpath("builtin.toml")))


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "swarm",
        help="the whole swarm on this machine: bus, one vehicle and one agent process per aircraft",
        description="Start a zenoh router, one `mission vehicle` and one `mission start` per aircraft (separate "
        "processes, ready when each agent's liveliness token appears), fly for DURATION vehicle seconds with a "
        "live status table on a terminal, stop everything (also on Ctrl-C), then print the summary JSON "
        "computed from the flight logs and write the figures. With no SCENARIO, flies the built-in one. Prints "
        "one line on stderr saying whether every aircraft converged (within 1% of its expected radius and rate "
        "over the last 10% of the flight). Exit 0 if all converged, 1 if any did not, 2 on bad input, 130 if "
        "interrupted.",
    )
    parser.add_argument("scenario", nargs="?", type=Path, help="scenario TOML file (default: built in)")
    parser.add_argument("--backend", default="mock", choices=backend_names(), help="vehicle physics (default mock)")
    parser.add_argument(
        "--time-scale",
        type=float,
        default=DEFAULT_TIME_SCALE,
        metavar="K",
        help=f"simulated seconds per wall second (default {DEFAULT_TIME_SCALE:g})",
    )
    parser.add_argument(
        "--duration",
        type=float,
        metavar="S",
        help="vehicle seconds to fly under agent control (default: the scenario's [sim] duration)",
    )
    parser.add_argument("--json", metavar="PATH|-", help="write the summary JSON to PATH ('-': stdout; default stdout)")
    parser.add_argument(
        "--log-dir", type=Path, metavar="DIR", help="flight logs and process stderr (default: a new temp dir)"
    )
    parser.add_argument("--plot", metavar="DIR", help="write the paper's figures (PNG) into DIR")
    parser.add_argument(
        "--roll-rate",
        type=float,
        metavar="DEG_S",
        help="mock vehicles' roll-rate limit (default: the vehicle's; the paper's toy cases need ~1000)",
    )
    parser.add_argument(
        "--vehicle-profile",
        choices=("arduplane", "strict"),
        default="arduplane",
        help="the vehicles' profile (`mission vehicle --profile`): strict exposes only ArduPlane's parameters",
    )
    parser.add_argument(
        "--vehicles-per-process",
        type=int,
        default=1,
        metavar="K",
        help="mock vehicles served K to a process, from one thread (default 1); agents stay one process each",
    )
    parser.add_argument(
        "--one-router",
        action="store_true",
        help="one zenoh router for the whole swarm on this machine instead of one per aircraft, meshed "
        "(the default, as aircraft fly): less CPU for large swarms; not with --hosts, --link, a partition "
        "or a router fault",
    )
    parser.add_argument(
        "--no-signing",
        action="store_true",
        help="unsigned MAVLink between agents and vehicles (default: a fresh signing passphrase per run, "
        "<log-dir>/signing.key, given to every vehicle and agent)",
    )
    parser.add_argument(
        "--monitor",
        type=int,
        metavar="PORT",
        help="also serve `mission monitor`'s live page on http://127.0.0.1:PORT/ (0: any free port)",
    )
    parser.add_argument(
        "--hosts",
        nargs="?",
        const="auto",
        choices=["auto", "netns", "loopback"],
        help="each aircraft (router, agent, vehicle) on its own emulated host: a network namespace on a bridge "
        "when root, else its own loopback address 127.0.0.x (default when given: auto)",
    )
    parser.add_argument(
        "--link",
        metavar="SPEC",
        help='router-to-router links through a link emulator, e.g. "loss=0.2,delay_ms=50,jitter_ms=20" '
        "(vehicle milliseconds; the routers speak TCP, so a loss is a retransmission delay)",
    )
    parser.add_argument(
        "--fault",
        metavar="T:ACTION:ID[:DUR]",
        action="append",
        default=[],
        help="inject a fault at vehicle time T, repeatable; ACTION: kill-agent, stop-agent (needs DUR), restart-agent (needs DUR: killed, started again after DUR), "
        "kill-vehicle, "
        "partition (needs DUR), restart-router (DUR = downtime, default 0), kill-router, "
        "rc-loss (needs DUR: the vehicle's RC link lost)",
    )
    parser.add_argument("--seed", type=int, help="seed of the link emulator's random draws")
    parser.add_argument(
        "--rt-priority",
        type=int,
        metavar="N",
        help="real-time scheduling (SCHED_FIFO) for the swarm on this machine: agents at priority N (1-98), "
        "vehicles above them (an autopilot on its own processor never waits for its agent), routers on the "
        "normal scheduler; needs root or CAP_SYS_NICE. Default: the normal scheduler for all",
    )
    parser.add_argument(
        "--uniform-gains",
        action="store_true",
        help="when the scenario gives no gains: fly the one certified uniform pair instead of designing each "
        "follower's gains (as `mission check --tune --refine` does; the default)",
    )
    secure = parser.add_mutually_exclusive_group()
    secure.add_argument(
        "--secure",
        dest="secure",
        action="store_true",
        default=True,
        help="authenticated bus (default): a CA and per-aircraft certificates made for the run in <log-dir>/keys, "
        "mutual TLS between every router and client, each aircraft may put only under its own key",
    )
    secure.add_argument("--insecure", dest="secure", action="store_false", help="plain TCP bus, no authentication")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mission.cli._common import check_output_file, prepare_output_dir, result_line, write_json
    from mission.faults import check_schedule, parse_fault
    from mission.linkemu import parse_link_spec
    from mission.plan import build_plan, require_flyable
    from mission.report import summarise, write_run_record
    from mission.report.summary import common_airspeed, common_traces
    from mission.scenario import load_scenario
    from mission.swarm.options import SwarmOptions, require_swarm_rt, vehicle_rt_priority
    from mission.swarm.run import Swarm, check_layout
    from mission.swarm.status import status_table

    path = args.scenario or builtin_scenario_path()
    scenario = load_scenario(path)
    if not args.time_scale > 0:
        raise MissionError(f"--time-scale must be > 0, got {args.time_scale:g}")
    if args.vehicles_per_process < 1:
        raise MissionError(f"--vehicles-per-process must be >= 1, got {args.vehicles_per_process}")
    if args.vehicles_per_process > 1 and args.backend != "mock":
        raise MissionError("--vehicles-per-process: only mock vehicles share a process (JSBSim needs a core each)")
    duration = args.duration if args.duration is not None else scenario.sim.duration_s
    if not 0 < duration <= MAX_DURATION_S:  # [sim]'s bound (docs/reference/scenario.md)
        raise MissionError(f"--duration must be in (0, {MAX_DURATION_S:g}] s, got {duration:g}")
    link = parse_link_spec(args.link) if args.link is not None else None
    faults = [parse_fault(text) for text in args.fault]
    check_schedule(faults, scenario.ids, duration)
    plan = build_plan(scenario)
    require_flyable(plan)
    if args.backend == "jsbsim":  # an airframe JSBSim cannot fly: refuse before starting anything
        from mission.check.airframe import refusal

        for v in scenario.vehicles:
            why = refusal(v.aircraft, v.speed_mps, v.bank_limits_deg)
            if why:
                raise MissionError(f"vehicle {v.id}: {why}")
    if args.monitor is not None and not 0 <= args.monitor <= 65535:
        raise MissionError(f"--monitor must be a port in 0..65535, got {args.monitor}")
    if args.rt_priority is not None:
        require_swarm_rt(args.rt_priority)
    check_output_file(args.json)
    prepare_output_dir(args.plot)
    prepare_output_dir(args.log_dir)
    log_dir = args.log_dir or Path(tempfile.mkdtemp(prefix=f"circumnav-{scenario.name}-"))
    opts = SwarmOptions(
        scenario_path=Path(path),
        backend=args.backend,
        time_scale=args.time_scale,
        duration_s=duration,
        log_dir=log_dir,
        roll_rate_dps=args.roll_rate,
        vehicle_profile=args.vehicle_profile,
        vehicles_per_process=args.vehicles_per_process,
        one_router=args.one_router,
        signing=not args.no_signing,
        monitor_port=args.monitor,
        hosts=args.hosts,
        link=link,
        faults=faults,
        seed=args.seed,
        secure=args.secure,
        rt_priority=args.rt_priority,
    )
    check_layout(opts)  # before the design: a refusal should not wait for it
    plan, opts = _gains(args, plan, opts)
    status = status_table(plan) if sys.stderr.isatty() else None
    print(
        f"mission swarm: {scenario.name}: {len(scenario.vehicles)} aircraft, {args.backend} vehicles, "
        f"time scale {args.time_scale:g}, {duration:g} s; logs in {log_dir}; MAVLink signing "
        + ("OFF (--no-signing)" if args.no_signing else f"on (fresh passphrase in {log_dir / 'signing.key'})")
        + (
            "; bus: mutual TLS + ACL, signed state (keys in the log dir)"
            if args.secure
            else "; bus: INSECURE (--insecure)"
        )
        + (f"; link {link}" if link else "")
        + (
            f"; real-time: agents SCHED_FIFO {args.rt_priority}, vehicles {vehicle_rt_priority(args.rt_priority)}"
            if args.rt_priority is not None
            else ""
        )
        + (f"; faults {', '.join(str(f) for f in faults)}" if faults else ""),
        file=sys.stderr,
        flush=True,
    )
    # SIGTERM and SIGHUP (the terminal closed) stop the swarm as Ctrl-C does: its children are
    # in their own sessions and would outlive an orchestrator ended by the default action.
    interrupt = lambda *_: (_ for _ in ()).throw(KeyboardInterrupt())  # noqa: E731
    previous = {sig: signal.signal(sig, interrupt) for sig in (signal.SIGTERM, signal.SIGHUP)}
    interrupted = False
    started = time.monotonic()
    flown = 0.0
    try:
        with Swarm(plan, opts) as swarm:
            where = f" on hosts {swarm.hosts.describe()}" if args.hosts else ""
            print(
                f"mission swarm: all {len(swarm.ids)} agents on the bus after {time.monotonic() - started:.1f} s"
                f" ({'one router per aircraft' if len(swarm.routers) > 1 else 'one router for this host'}){where}",
                file=sys.stderr,
                flush=True,
            )
            if swarm.monitor_url:
                print(f"mission swarm: live page {swarm.monitor_url}", file=sys.stderr, flush=True)
            try:
                flown = swarm.run_for(duration, status=status)
            except KeyboardInterrupt:
                interrupted = True
                flown = swarm.flown_s()
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    # The run record lets `mission report LOGDIR` reproduce this summary from the same logs.
    backend = f"swarm-{args.backend}"
    write_run_record(
        log_dir, swarm=swarm.swarm_name, backend=backend, duration=flown, time_scale=args.time_scale,
        interrupted=interrupted, scenario=scenario.name,
    )  # fmt: skip
    rep = summarise(plan, [log_dir], swarm.swarm_name, backend, flown, interrupted)
    summary, flown_plan, tracks = rep.summary, rep.flown_plan, rep.tracks
    write_json(summary, args.json or "-")
    if args.plot:
        from mission.analysis.plots import write_figures

        t, x, y, u = common_traces(flown_plan, tracks, args.time_scale)
        speeds = common_airspeed(flown_plan, tracks)
        paths = write_figures(flown_plan, t, x, y, u, args.plot, f" (swarm, {args.backend})", summary, speeds)
        print(f"figures: {', '.join(str(p) for p in paths)}", file=sys.stderr)
    print(result_line(summary), file=sys.stderr)
    if interrupted:
        return 130
    return 0 if summary["converged"] else 1


def _gains(args: argparse.Namespace, plan, opts):
    """The gains the swarm flies: the scenario's, or, when it gives none, each follower's designed
    (unless --uniform-gains) and written into the scenario every process then reads."""
    import dataclasses

    from mission.plan.roll_lag import BACKENDS
    from mission.swarm.design import design_for_swarm, design_lines, wants_design, write_designed_scenario

    sc = plan.scenario
    if wants_design(plan) and not args.uniform_gains:
        # designed for the run `mission check` judges ([sim]), whatever --duration this flight has
        design = design_for_swarm(plan, args.backend, sc.sim.duration_s, sc.sim.dt_s)
        for line in design_lines(design, args.backend if args.backend in BACKENDS else "mock"):
            print(line, file=sys.stderr)
        path, _ = write_designed_scenario(opts.scenario_path, design.design, opts.log_dir)
        print(f"mission swarm: the swarm flies {path}", file=sys.stderr, flush=True)
        return design.design.plan, dataclasses.replace(opts, scenario_path=path)
    from mission.cli._common import announce_gains

    announce_gains(plan, "swarm")
    return plan, opts
