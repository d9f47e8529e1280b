"""`mission start`: one aircraft's agent (vehicle link + swarm bus + guidance)."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import signal
import sys
import threading
import time
from pathlib import Path

from mission.agent.core import FORMATION_TIMEOUT_S, STALE_TIMEOUT_S
from mission.agent.safehold import HOLD_TIMEOUT_S
from mission.cli._common import DEFAULT_PORT_BASE, add_aircraft_arguments, add_bus_arguments, add_realtime_argument
from mission.errors import MissionError
from vehicles.mavlink_profile import COMPANION_COMPONENT, SETPOINT_TIMEOUT_S, mavlink

# An agent of this aircraft that died (a crash, kill -9) still owns the vehicle's steering for the
# setpoint timeout after its last setpoint (simulated seconds): a restart waits this long (wall
# seconds; enough down to time scale 0.5) for that to end rather than refuse at once.
OWN_LAPSE_WAIT_S = 2.0 * SETPOINT_TIMEOUT_S


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "start",
        help="one aircraft's agent: steer a vehicle over MAVLink, cooperate over the swarm bus",
        description="Connect to the vehicle (GUIDED, arm, speed, altitude), join the swarm bus, choose an "
        "out-neighbour under the scenario's graph rule from what is heard, and stream bank setpoints at the "
        "control rate. Writes <log-dir>/aircraft-N-K.jsonl and .tlog (K: this start, never overwritten). Stops on SIGINT/SIGTERM.",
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
        help="where aircraft-N-K.jsonl and .tlog go, K = 1, 2, ... per start (default ./logs)",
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


def _steering_owner_after_own_lapse(link, aircraft_id: int, log) -> int | None:
    """The vehicle's steering owner (``MavlinkVehicleLink.steering_owner``). If the owner has our
    own ids it may be our previous life: wait, bounded, for its ownership to end; a live twin
    (another agent for this aircraft) keeps it, and is then refused like any other owner."""
    owner = link.steering_owner()
    if owner != aircraft_id * 256 + COMPANION_COMPONENT:
        return owner
    log.event(0.0, f"the vehicle is steered by our own ids (an earlier agent?): waiting up to {OWN_LAPSE_WAIT_S:g} s")
    print(
        f"mission start: aircraft {aircraft_id}: the vehicle is steered by this aircraft's own ids (an agent that just "
        f"stopped owns it for {SETPOINT_TIMEOUT_S:g} s after its last setpoint); waiting up to {OWN_LAPSE_WAIT_S:g} s",
        file=sys.stderr,
    )
    deadline = time.monotonic() + OWN_LAPSE_WAIT_S
    while owner and time.monotonic() < deadline:
        time.sleep(0.2)
        now = link.steering_owner()
        if now is not None:  # a read lost on the link is no news: the vehicle does report an owner
            owner = now
    return owner


def run(args: argparse.Namespace) -> int:
    from mission.agent.core import AgentCore, params_from_plan
    from mission.agent.flightlog import FlightLog, TlogWriter
    from mission.agent.formation import FORMATION_EXCHANGE_S, exchange_start_positions
    from mission.agent.presence import id_present
    from mission.agent.runner import AgentRunner
    from mission.agent.tlog_link import TloggedVehicleLink
    from mission.agent.vehicle_limits import require_holdable, steering_limits
    from mission.bus import BusConfig, Plausibility, SwarmBus
    from mission.bus.config import use_one_runtime_thread
    from mission.plan import build_plan, require_flyable
    from mission.realtime import check_priority, require_permitted, run_realtime, scheduling_of
    from mission.scenario import load_scenario
    from vehicles.transport.budget import agent_stream_rates

    if args.rt_priority is not None:  # asked now, taken once armed (below)
        require_permitted(check_priority(args.rt_priority))
    use_one_runtime_thread()  # before any zenoh session (pre-flight's included) opens
    scenario = load_scenario(args.scenario)
    if args.id not in scenario.ids:
        raise MissionError(f"{scenario.source}: no vehicle with id {args.id} (ids: {list(scenario.ids)})")
    for name in ("stale_timeout", "formation_timeout", "hold_timeout", "connect_timeout"):
        if not getattr(args, name) > 0:
            raise MissionError(f"--{name.replace('_', '-')} must be > 0")
    plan = build_plan(scenario)
    require_flyable(plan)
    params = params_from_plan(
        plan,
        args.id,
        stale_s=args.stale_timeout,
        formation_timeout_s=args.formation_timeout,
        hold_timeout_s=args.hold_timeout,
    )
    spec = scenario.vehicle(args.id)
    key = read_signing_key(args.signing_key) if args.signing_key is not None else None
    url = args.vehicle or f"udpout:127.0.0.1:{DEFAULT_PORT_BASE + args.id}"
    bus_config = BusConfig(swarm=args.swarm, connect=tuple(args.bus), zenoh_config=args.zenoh_config)
    # One agent per aircraft: ask the bus before opening logs or sending the vehicle anything.
    if id_present(bus_config, args.id):
        raise MissionError(
            f"aircraft {args.id} already has an agent on swarm {args.swarm!r} (its presence token is on the bus); "
            f"refusing to start a second one (nothing was sent to {url})"
        )

    _preflight(args, scenario, url, bus_config, key)

    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)}
    log = FlightLog.create(
        args.log_dir,
        args.id,
        {
            "id": args.id,
            "role": spec.role,
            "scenario": scenario.name,
            "source": scenario.source,
            "graph": scenario.guidance.graph,
            "rate_hz": params.rate_hz,
            "c1": params.c1,
            "c2": params.c2,
            "speed": spec.speed_mps,
            "u_min": params.u_min,
            "u_max": params.u_max,
            "orbit_radius": params.orbit_radius_m,
            "orbit_direction": params.orbit_direction,
            "vehicle": url,
            "swarm": args.swarm,
            "signed": key is not None,
            # the control loop's: "other 0", or "fifo 20" (taken once armed, before the loop)
            "scheduling": f"fifo {args.rt_priority}"
            if args.rt_priority is not None
            else " ".join(map(str, scheduling_of())),
            "scenario_toml": Path(args.scenario).read_text(encoding="utf-8"),
        },
    )
    jsonl = log.path
    tlog = TlogWriter(log.tlog_path)
    link = TloggedVehicleLink(url, args.id, scenario.world.origin, tlog=tlog, signing_key=key)
    try:
        info = link.connect(args.connect_timeout)
        # One controller at a time: we have not steered yet, so any owner is someone else (another
        # agent for this aircraft on another bus, a ground station). Ask before commanding.
        owner = _steering_owner_after_own_lapse(link, args.id, log)
        if owner:
            raise MissionError(
                f"vehicle {args.id} on {url} is being steered by system {owner // 256} component {owner % 256} "
                "(its CN_STEER_OWNER parameter): another controller is flying it; refusing to take over (nothing was "
                "commanded; its ownership ends 3 s after its last setpoint)"
            )
        if owner is None:
            log.event(0.0, "the vehicle does not report CN_STEER_OWNER: steering ownership not checked")
        # Know the vehicle before commanding it: steer within the tighter of its bank limits and
        # the scenario's, and refuse a flight those cannot hold.
        vehicle_bank = link.bank_limits_deg()
        limits = steering_limits(
            args.id, spec.bank_limits_deg, None if vehicle_bank is None else vehicle_bank[0], spec.speed_mps,
            "none" if vehicle_bank is None else vehicle_bank[1],
        )  # fmt: skip
        if limits.warning:
            print(f"mission start: warning: {limits.warning}", file=sys.stderr, flush=True)
            log.event(0.0, f"warning: {limits.warning}")
        require_holdable(args.id, limits, plan.vehicle(args.id).omega_root)
        params = dataclasses.replace(params, u_min=limits.turn_rate[0], u_max=limits.turn_rate[1])
        log.event(0.0, "steering limits", bank_deg=list(limits.bank_deg), u_min=params.u_min, u_max=params.u_max)
        # SYS_STATUS (not used by the agent): 1 Hz, ArduPilot's usual SR_EXT_STAT, instead of 10: fewer
        # packets to decode, nothing lost. On a serial link every other stream is planned against the
        # baud too (slowed when narrow) and the budget printed.
        rates, link_budget = agent_stream_rates(
            url, params.rate_hz, signed=key is not None, fixed={mavlink.MAVLINK_MSG_ID_SYS_STATUS: 1.0}
        )
        if link_budget is not None:
            print(f"mission start: aircraft {args.id} {link_budget.describe()}", file=sys.stderr, flush=True)
            if link_budget.worst_share > 1.0:
                print(f"mission start: warning: the link to aircraft {args.id} is too narrow", file=sys.stderr)
        with contextlib.ExitStack() as on_bus:
            # Peers' clocks may run ahead of ours by as much as our own stale timeout tolerates.
            plausible = Plausibility.from_scenario(scenario, clock_slack_s=max(1.0, args.stale_timeout))

            core = AgentCore(params)

            def join_swarm() -> SwarmBus:
                # Presence (the liveliness token) appears only now: a present agent has its vehicle.
                bus = on_bus.enter_context(SwarmBus(bus_config, own_id=args.id, plausibility=plausible))
                if args.wait_for_swarm is not None:
                    everyone = set(scenario.ids)
                    if not bus.wait_until(lambda b: everyone <= b.alive_ids(), args.wait_for_swarm, 0.002):
                        missing = sorted(everyone - bus.alive_ids())
                        raise MissionError(
                            f"aircraft {missing} did not join the swarm within {args.wait_for_swarm:g} s"
                        )
                    # Everyone is here: where each one stands, before anyone moves (the formation
                    # snapshot; mission.agent.formation says why it is not taken in flight). Not
                    # for a vehicle already flying (an agent restarted in flight): there is no
                    # start to exchange, and the in-flight snapshot is the right one.
                    held = link.state()
                    if held is not None and held.armed:
                        log.event(0.0, "formation exchange skipped: the vehicle is already armed")
                        return bus
                    exchanged = exchange_start_positions(link, bus, params, everyone, FORMATION_EXCHANGE_S)
                    core.seed_formation(exchanged.positions)
                    # Subscribed now, before arming, so that it delivers from our first tick: one
                    # declared at that tick took up to ~1 s to deliver on a busy router.
                    bus.follow(core.tree_edge)
                    heard = {str(i): [round(x, 2), round(y, 2)] for i, (x, y) in sorted(exchanged.positions.items())}
                    missing = f"; not heard {list(exchanged.missing)}" if exchanged.missing else ""
                    log.event(
                        0.0,
                        f"formation exchange: {len(heard)} start positions in {exchanged.elapsed_s:.2f} s{missing}",
                        positions=heard,
                    )
                return bus

            bus = link.prepare_guided(spec.speed_mps, spec.altitude_m, stream_rates_hz=rates, before_arm=join_swarm)
            log.event(
                0.0,
                f"vehicle {info.system_id} at {info.address}: GUIDED, armed, {spec.speed_mps:g} m/s, "
                f"{spec.altitude_m:g} m",
            )
            if args.rt_priority is not None:
                # Only now: the start-up (imports, the formation exchange's 2 ms polling) does not
                # need it, and 50 agents doing it under SCHED_FIFO used up the kernel's real-time
                # budget (95% of each second) so that the whole swarm was throttled for 0.2-0.3 s
                # in its first second of flight. Every thread there is now is set, and later ones
                # inherit it.
                run_realtime(args.rt_priority)
                log.event(0.0, f"real-time: SCHED_FIFO {args.rt_priority} for the control loop")
            print(
                f"mission start: aircraft {args.id} ({spec.role}) flying {url}{', signed' if key else ''}, "
                f"on swarm {args.swarm!r}; log {jsonl}",
                flush=True,
            )
            runner = AgentRunner(core, link, bus, log, spec.speed_mps)
            stats = runner.run(stop)
            bus_stats = bus.stats
        why = f" ({runner.stop_reason})" if runner.stop_reason else ""
        overrides = f", {runner.watch.overrides} pilot override(s)" if runner.watch.overrides else ""
        print(
            f"mission start: aircraft {args.id} stopped{why}: {stats.ticks} ticks, deadlines met "
            f"{100 * stats.met_fraction:.2f}%, bus dropped {bus_stats.dropped or 0}{overrides}",
            file=sys.stderr,
            flush=True,
        )
        log.event(
            runner.last_time_s,
            "stopped",
            ticks=stats.ticks,
            missed=stats.missed,
            skipped=stats.skipped,
            late=stats.late,
            bus_dropped=bus_stats.dropped,
            link=link.counters,
        )
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        link.close()
        log.close()
        tlog.close()
    return 0


def read_signing_key(path: Path) -> bytes:
    """The 32-byte MAVLink signing secret from a passphrase file (SPEC §6: SHA-256 of it, as MAVProxy's
    `signing setup`), the same function the vehicle uses; one clear line if unusable."""
    from vehicles.signing import read_key_file

    return read_key_file(path)


def _preflight(args: argparse.Namespace, scenario, url: str, bus_config, key: bytes | None) -> None:
    """`mission preflight`'s checks before the first command; a no-go refuses to fly."""
    from mission.preflight.run import PreflightNoGo, go, preflight, summary

    if args.skip_preflight:
        print(
            f"mission start: WARNING: aircraft {args.id}: --skip-preflight: flying WITHOUT the go/no-go checks "
            "(firmware, ids, limits, failsafe, fence, signing, bus)",
            file=sys.stderr,
            flush=True,
        )
        return
    checks = preflight(scenario, args.id, url, key=key, bus_config=bus_config, heartbeat_timeout_s=args.connect_timeout)
    # stderr: stdout's first line stays "... flying ..." (what scripts and `mission swarm` wait for)
    if not go(checks):
        for check in checks:
            if not check.ok:
                print(f"mission start: {check.line()}", file=sys.stderr, flush=True)
        raise PreflightNoGo(f"{summary(checks, args.id)}; fix them, or --skip-preflight to fly anyway")
    print(f"mission start: {summary(checks, args.id)}", file=sys.stderr, flush=True)


if __name__ == "__main__":
    from mission.cli import run_one

    sys.exit(run_one("start"))
