"""One aircraft's agent from nothing to flying: what ``mission start`` runs (docs/reference/cli.md).

The steps, in order, each a function below:

1. :func:`prepare`: the scenario, its plan, the agent's parameters, the signing key; refuse a
   second agent for the aircraft (its presence token on the bus) and run the preflight checks;
2. :func:`connect_vehicle`: connect, and refuse a vehicle another controller steers
   (:func:`verify_ownership`);
3. :func:`fit_steering_limits`: steer within the tighter of the vehicle's and the scenario's bank
   limits, refuse a flight those cannot hold;
4. :func:`take_control`: the GUIDED start sequence, with :func:`join_swarm` (presence, the wait
   for the swarm and the formation exchange) just before arming;
5. :func:`run_agent` (steps 2-4 and the flight): the control loop until ``stop``, then
   :func:`report_stop`'s summary line.

Nothing here prints: the lines for the operator go to a :class:`Console` (the CLI's stdout and
stderr).
"""

from __future__ import annotations

import contextlib
import dataclasses
import threading
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from mission.agent.core import FORMATION_TIMEOUT_S, STALE_TIMEOUT_S, AgentCore, AgentParams, params_from_plan
from mission.agent.runner import AgentRunner, LoopStats
from mission.agent.safehold import HOLD_TIMEOUT_S
from mission.errors import CommandRejected, MissionError
from vehicles.mavlink_profile import COMPANION_COMPONENT, SETPOINT_TIMEOUT_S, mavlink

if TYPE_CHECKING:
    from mission.agent.flightlog import FlightLog
    from mission.bus import BusConfig, SwarmBus
    from mission.bus.inbox import BusStats
    from mission.link import VehicleInfo, VehicleLink
    from mission.plan import Plan
    from mission.scenario import Scenario, VehicleSpec

# An agent of this aircraft that died (a crash, kill -9) still owns the vehicle's steering for the
# setpoint timeout after its last setpoint (simulated seconds): a restart waits this long (wall
# seconds; enough down to time scale 0.5) for that to end rather than refuse at once.
OWN_LAPSE_WAIT_S = 2.0 * SETPOINT_TIMEOUT_S


@dataclass(frozen=True)
class StartOptions:
    """What ``mission start`` was asked to do (its flags; docs/reference/cli.md)."""

    scenario_path: Path
    aircraft_id: int
    vehicle_url: str  # pymavlink form, e.g. udpout:127.0.0.1:14551
    swarm: str = "default"
    bus_connect: tuple[str, ...] = ()
    zenoh_config: Path | None = None
    trust_dir: Path | None = None  # the swarm's trust directory: signed state (mission.bus.trust)
    log_dir: Path = Path("logs")
    stale_timeout_s: float = STALE_TIMEOUT_S
    formation_timeout_s: float = FORMATION_TIMEOUT_S
    hold_timeout_s: float = HOLD_TIMEOUT_S
    connect_timeout_s: float = 10.0
    wait_for_swarm_s: float | None = None  # wall seconds; None: take control at once
    signing_key_file: Path | None = None
    skip_preflight: bool = False
    rt_priority: int | None = None  # SCHED_FIFO once armed; None: the normal scheduler

    # the flag each positive duration came from (its error names it)
    POSITIVE = (
        ("stale_timeout_s", "--stale-timeout"),
        ("formation_timeout_s", "--formation-timeout"),
        ("hold_timeout_s", "--hold-timeout"),
        ("connect_timeout_s", "--connect-timeout"),
    )


@dataclass(frozen=True)
class Console:
    """Where the start-up's lines for the operator go: ``out`` (stdout: its first line is the
    "... flying ..." that scripts and ``mission swarm`` wait for) and ``err`` (stderr)."""

    out: Callable[[str], None]
    err: Callable[[str], None]


@dataclass(frozen=True)
class Prepared:
    """What the start-up knows before it sends the vehicle anything."""

    scenario: Scenario
    plan: Plan
    params: AgentParams
    spec: VehicleSpec
    key: bytes | None
    bus_config: BusConfig


def prepare(o: StartOptions, console: Console) -> Prepared:
    """Load and check everything the flight needs; refuse a second agent and a preflight no-go."""
    from mission.agent.flightlog import check_free_space
    from mission.agent.presence import id_present
    from mission.bus import BusConfig
    from mission.bus.config import use_one_runtime_thread
    from mission.plan import build_plan, require_flyable
    from mission.realtime import check_priority, require_permitted
    from mission.scenario import load_scenario
    from vehicles.signing import read_key_file

    if o.rt_priority is not None:  # asked now, taken once armed (go_realtime)
        require_permitted(check_priority(o.rt_priority))
    use_one_runtime_thread()  # before any zenoh session (pre-flight's included) opens
    scenario = load_scenario(o.scenario_path)
    if o.aircraft_id not in scenario.ids:
        raise MissionError(f"{scenario.source}: no vehicle with id {o.aircraft_id} (ids: {list(scenario.ids)})")
    for name, flag in StartOptions.POSITIVE:
        if not getattr(o, name) > 0:
            raise MissionError(f"{flag} must be > 0")
    # A full disk no longer stops a flying agent (mission/agent/flightlog.py), but it would fly
    # without a record: refuse to arm on one, before anything is sent to the vehicle.
    if no_room := check_free_space(o.log_dir):
        raise MissionError(f"{no_room}; nothing was sent to {o.vehicle_url}")
    plan = build_plan(scenario)
    require_flyable(plan)
    params = params_from_plan(
        plan,
        o.aircraft_id,
        stale_s=o.stale_timeout_s,
        formation_timeout_s=o.formation_timeout_s,
        hold_timeout_s=o.hold_timeout_s,
    )
    key = read_key_file(o.signing_key_file) if o.signing_key_file is not None else None
    bus_config = BusConfig(swarm=o.swarm, connect=o.bus_connect, zenoh_config=o.zenoh_config, trust_dir=o.trust_dir)
    # One agent per aircraft: ask the bus before opening logs or sending the vehicle anything.
    if id_present(bus_config, o.aircraft_id):
        raise MissionError(
            f"aircraft {o.aircraft_id} already has an agent on swarm {o.swarm!r} (its presence token is on the "
            f"bus); refusing to start a second one (nothing was sent to {o.vehicle_url})"
        )
    run_preflight(o, scenario, bus_config, key, console, plan)
    return Prepared(scenario, plan, params, scenario.vehicle(o.aircraft_id), key, bus_config)


def run_preflight(
    o: StartOptions, scenario: Scenario, bus_config: BusConfig, key: bytes | None, console: Console, plan=None
):
    """`mission preflight`'s checks before the first command; a no-go refuses to fly."""
    from mission.preflight.run import PreflightNoGo, go, preflight, summary

    if o.skip_preflight:
        console.err(
            f"mission start: WARNING: aircraft {o.aircraft_id}: --skip-preflight: flying WITHOUT the go/no-go "
            "checks (firmware, ids, limits, failsafe, fence, signing, bus)"
        )
        return
    checks = preflight(
        scenario,
        o.aircraft_id,
        o.vehicle_url,
        key=key,
        bus_config=bus_config,
        heartbeat_timeout_s=o.connect_timeout_s,
        plan=plan,
    )
    # stderr: stdout's first line stays "... flying ..." (what scripts and `mission swarm` wait for)
    if not go(checks):
        for check in checks:
            if not check.ok:
                console.err(f"mission start: {check.line()}")
        raise PreflightNoGo(f"{summary(checks, o.aircraft_id)}; fix them, or --skip-preflight to fly anyway")
    console.err(f"mission start: {summary(checks, o.aircraft_id)}")


def open_flight_log(o: StartOptions, p: Prepared) -> FlightLog:
    """``<log-dir>/agent-N-K.jsonl``, its header saying what this start flies and how."""
    from mission.agent.flightlog import FlightLog
    from mission.realtime import scheduling_of

    params, spec = p.params, p.spec
    header = {
        "id": o.aircraft_id,
        "role": spec.role,
        "scenario": p.scenario.name,
        "source": p.scenario.source,
        "graph": p.scenario.guidance.graph,
        "rate_hz": params.rate_hz,
        "c1": params.c1,
        "c2": params.c2,
        "speed": spec.speed_mps,
        "u_min": params.u_min,
        "u_max": params.u_max,
        "orbit_radius": params.orbit_radius_m,
        "orbit_direction": params.orbit_direction,
        "vehicle": o.vehicle_url,
        "swarm": o.swarm,
        "signed": p.key is not None,
        # the control loop's: "other 0", or "fifo 20" (taken once armed, before the loop)
        "scheduling": f"fifo {o.rt_priority}" if o.rt_priority is not None else " ".join(map(str, scheduling_of())),
        "scenario_toml": Path(o.scenario_path).read_text(encoding="utf-8"),
    }
    return FlightLog.create(o.log_dir, o.aircraft_id, header)


# --- the vehicle --------------------------------------------------------------------------------
def connect_vehicle(link: VehicleLink, o: StartOptions, log: FlightLog, console: Console) -> VehicleInfo:
    """Connect (identity pinned by the link) and make sure nobody else steers the vehicle."""
    info = link.connect(o.connect_timeout_s)
    verify_ownership(link, o, log, console)
    return info


def verify_ownership(link: VehicleLink, o: StartOptions, log: FlightLog, console: Console) -> None:
    """One controller at a time: we have not steered yet, so any owner is someone else (another
    agent for this aircraft on another bus, a ground station). Asked before commanding."""
    owner = steering_owner_after_own_lapse(link, o.aircraft_id, log, console)
    if owner:
        raise MissionError(
            f"vehicle {o.aircraft_id} on {o.vehicle_url} is being steered by system {owner // 256} component "
            f"{owner % 256} (its CN_STEER_OWNER parameter): another controller is flying it; refusing to take over "
            "(nothing was commanded; its ownership ends 3 s after its last setpoint)"
        )
    if owner is None:
        log.event(
            0.0,
            "the vehicle does not report CN_STEER_OWNER (a real ArduPlane has none): steering ownership not checked",
        )


def steering_owner_after_own_lapse(
    link: VehicleLink, aircraft_id: int, log: FlightLog, console: Console | None = None
) -> int | None:
    """The vehicle's steering owner (``MavlinkVehicleLink.steering_owner``). If the owner has our
    own ids it may be our previous life: wait, bounded, for its ownership to end; a live twin
    (another agent for this aircraft) keeps it, and is then refused like any other owner."""
    owner = link.steering_owner()
    if owner != aircraft_id * 256 + COMPANION_COMPONENT:
        return owner
    log.event(0.0, f"the vehicle is steered by our own ids (an earlier agent?): waiting up to {OWN_LAPSE_WAIT_S:g} s")
    if console is not None:
        console.err(
            f"mission start: aircraft {aircraft_id}: the vehicle is steered by this aircraft's own ids (an agent "
            f"that just stopped owns it for {SETPOINT_TIMEOUT_S:g} s after its last setpoint); waiting up to "
            f"{OWN_LAPSE_WAIT_S:g} s"
        )
    deadline = time.monotonic() + OWN_LAPSE_WAIT_S
    while owner and time.monotonic() < deadline:
        time.sleep(0.2)
        now = link.steering_owner()
        if now is not None:  # a read lost on the link is no news: the vehicle does report an owner
            owner = now
    return owner


def fit_steering_limits(
    link: VehicleLink, o: StartOptions, p: Prepared, log: FlightLog, console: Console
) -> AgentParams:
    """Know the vehicle before commanding it: the agent's parameters with the turn-rate limits of
    the tighter of its bank limits and the scenario's; a flight those cannot hold is refused."""
    from mission.agent.vehicle_limits import require_holdable, steering_limits

    vehicle_bank = link.bank_limits_deg()
    limits = steering_limits(
        o.aircraft_id, p.spec.bank_limits_deg, None if vehicle_bank is None else vehicle_bank[0], p.spec.speed_mps,
        "none" if vehicle_bank is None else vehicle_bank[1],
    )  # fmt: skip
    if limits.warning:
        console.err(f"mission start: warning: {limits.warning}")
        log.event(0.0, f"warning: {limits.warning}")
    require_holdable(o.aircraft_id, limits, p.plan.vehicle(o.aircraft_id).omega_root)
    params = dataclasses.replace(p.params, u_min=limits.turn_rate[0], u_max=limits.turn_rate[1])
    log.event(0.0, "steering limits", bank_deg=list(limits.bank_deg), u_min=params.u_min, u_max=params.u_max)
    return params


def plan_stream_rates(o: StartOptions, params: AgentParams, key: bytes | None, console: Console) -> dict[int, float]:
    """The telemetry rates to ask for. SYS_STATUS (not used by the agent): 1 Hz, ArduPilot's usual
    SR_EXT_STAT, instead of 10: fewer packets to decode, nothing lost. On a serial link every
    other stream is planned against the baud too (slowed when narrow) and the budget printed."""
    from vehicles.transport.budget import agent_stream_rates

    rates, link_budget = agent_stream_rates(
        o.vehicle_url, params.rate_hz, signed=key is not None, fixed={mavlink.MAVLINK_MSG_ID_SYS_STATUS: 1.0}
    )
    if link_budget is not None:
        console.err(f"mission start: aircraft {o.aircraft_id} {link_budget.describe()}")
        share = link_budget.worst_share  # None only without a known baud (not on serial)
        if share is not None and share > 1.0:
            console.err(f"mission start: warning: the link to aircraft {o.aircraft_id} is too narrow")
    return rates


def take_control(
    link: VehicleLink, spec: VehicleSpec, rates: Mapping[int, float], before_arm: Callable[[], SwarmBus]
) -> SwarmBus:
    """The GUIDED start sequence (:func:`mission.link.guided.prepare_guided`): GUIDED, streams,
    airspeed and altitude, ``before_arm()`` (joining the swarm), arm. Returns the joined bus."""
    bus = link.prepare_guided(spec.speed_mps, spec.altitude_m, stream_rates_hz=rates, before_arm=before_arm)
    if bus is None:  # before_arm always returns the bus; a link that did not call it is a bug here
        raise MissionError(f"vehicle {link.system_id}: the start sequence did not join the swarm")
    return bus


def set_guided_target(link: VehicleLink, info: VehicleInfo, o: StartOptions, p: Prepared, log, console) -> None:
    """In GUIDED, before the first setpoint: DO_REPOSITION to the aircraft's own orbit about the
    target (:func:`mission.agent.safehold.hold_orbit`), so that the autopilot's own 3 s GUIDED
    timeout keeps a dead, frozen or cut-off agent's aircraft on that orbit at its altitude layer
    (ArduPlane: entering GUIDED made the target where it was). ArduPilot only: PX4 would leave
    OFFBOARD for its Hold mode."""
    from mission.agent.safehold import hold_orbit

    if info.autopilot != mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA:
        log.event(0.0, f"GUIDED target not set: autopilot {info.autopilot} is not ArduPilot")
        return
    orbit = hold_orbit(p.plan, o.aircraft_id)
    if orbit is None:
        console.err(f"mission start: warning: aircraft {o.aircraft_id}: no planned orbit; GUIDED target not set")
        log.event(0.0, "warning: no planned orbit: GUIDED target left where GUIDED was entered")
        return
    try:
        link.reposition(*orbit.centre_m, orbit.altitude_m, orbit.radius_m, orbit.ccw)
    except CommandRejected as exc:
        console.err(f"mission start: warning: aircraft {o.aircraft_id}: GUIDED target refused ({exc})")
        log.event(0.0, f"warning: GUIDED target refused: {exc}")
        return
    log.event(0.0, f"GUIDED target (the autopilot's hold if the agent stops): {orbit.describe()}")


# --- the swarm ----------------------------------------------------------------------------------
def join_swarm(
    on_bus: contextlib.ExitStack, link: VehicleLink, o: StartOptions, p: Prepared, core: AgentCore, log: FlightLog
) -> SwarmBus:
    """Open the bus (presence, the liveliness token, appears only now: a present agent has its
    vehicle) and, with ``--wait-for-swarm``, wait for everyone and exchange start positions."""
    from mission.bus import Plausibility, SwarmBus

    # Peers' clocks may run ahead of ours by as much as our own stale timeout tolerates.
    plausible = Plausibility.from_scenario(p.scenario, clock_slack_s=max(1.0, o.stale_timeout_s))
    bus = on_bus.enter_context(SwarmBus(p.bus_config, own_id=o.aircraft_id, plausibility=plausible))
    if o.wait_for_swarm_s is not None:
        wait_for_everyone(link, bus, o.wait_for_swarm_s, p.scenario.ids, core, log)
    return bus


def wait_for_everyone(
    link: VehicleLink, bus: SwarmBus, wait_s: float, ids: Iterable[int], core: AgentCore, log: FlightLog
) -> None:
    """Wait up to ``wait_s`` wall seconds for every aircraft of the scenario to be on the bus, then
    exchange start positions (the formation snapshot; mission.agent.formation says why it is not
    taken in flight). Not for a vehicle already flying (an agent restarted in flight): there is
    no start to exchange, and the in-flight snapshot is the right one."""
    from mission.agent.formation import FORMATION_EXCHANGE_S, exchange_start_positions

    everyone = set(ids)
    if not bus.wait_until(lambda b: everyone <= b.alive_ids(), wait_s, 0.002):
        missing = sorted(everyone - bus.alive_ids())
        raise MissionError(f"aircraft {missing} did not join the swarm within {wait_s:g} s")
    held = link.state()
    if held is not None and held.armed:
        log.event(0.0, "formation exchange skipped: the vehicle is already armed")
        return
    exchanged = exchange_start_positions(link, bus, core.p, everyone, FORMATION_EXCHANGE_S)
    core.seed_formation(exchanged.positions)
    # Subscribed now, before arming, so that it delivers from our first tick: one declared at
    # that tick took up to ~1 s to deliver on a busy router.
    bus.follow(core.tree_edge)
    heard = {str(i): [round(x, 2), round(y, 2)] for i, (x, y) in sorted(exchanged.positions.items())}
    missing_text = f"; not heard {list(exchanged.missing)}" if exchanged.missing else ""
    log.event(
        0.0,
        f"formation exchange: {len(heard)} start positions in {exchanged.elapsed_s:.2f} s{missing_text}",
        positions=heard,
    )


# --- flying -------------------------------------------------------------------------------------
def go_realtime(o: StartOptions, log: FlightLog) -> None:
    """SCHED_FIFO, only now: the start-up (imports, the formation exchange's 2 ms polling) does not
    need it, and 50 agents doing it under SCHED_FIFO used up the kernel's real-time budget (95% of
    each second) so that the whole swarm was throttled for 0.2-0.3 s in its first second of
    flight. Every thread there is now is set, and later ones inherit it."""
    from mission.realtime import run_realtime

    if o.rt_priority is not None:
        run_realtime(o.rt_priority)
        log.event(0.0, f"real-time: SCHED_FIFO {o.rt_priority} for the control loop")


def run_agent(o: StartOptions, p: Prepared, stop: threading.Event, console: Console) -> None:
    """Everything after :func:`prepare`: the logs, the vehicle, the swarm, then the flight until
    ``stop`` is set (or the runner stops itself), and one summary line."""
    from mission.agent.handover import Handover
    from mission.agent.tlog_link import TloggedVehicleLink, agent_tlog

    log = open_flight_log(o, p)
    if log.tlog_path is None:  # FlightLog.create always names one
        log.close()
        raise MissionError(f"{log.path}: no .tlog name was reserved beside it")
    tlog = agent_tlog(log.tlog_path, o.aircraft_id)
    link = TloggedVehicleLink(o.vehicle_url, o.aircraft_id, p.scenario.world.origin, tlog=tlog, signing_key=p.key)
    try:
        info = connect_vehicle(link, o, log, console)
        params = fit_steering_limits(link, o, p, log, console)
        rates = plan_stream_rates(o, params, p.key, console)
        with contextlib.ExitStack() as on_bus:
            core = AgentCore(params)
            bus = take_control(link, p.spec, rates, lambda: join_swarm(on_bus, link, o, p, core, log))
            set_guided_target(link, info, o, p, log, console)
            log.event(
                0.0,
                f"vehicle {info.system_id} at {info.address}: {getattr(link, 'steer_mode', 'GUIDED')}, armed, "
                f"{p.spec.speed_mps:g} m/s, "
                f"{p.spec.altitude_m:g} m",
                autopilot=getattr(getattr(link, "profile", None), "name", ""),
            )
            go_realtime(o, log)
            console.out(
                f"mission start: aircraft {o.aircraft_id} ({p.spec.role}) flying {o.vehicle_url}"
                f"{', signed' if p.key else ''}, on swarm {o.swarm!r}; log {log.path}"
            )
            again = lambda: threading.Thread(  # noqa: E731  (a command round trip, off the control loop)
                target=set_guided_target, args=(link, info, o, p, log, console), daemon=True
            ).start()
            runner = AgentRunner(
                core,
                link,
                bus,
                log,
                p.spec.speed_mps,
                on_guided_again=again,
                handover=Handover.of(link, p.plan, o.aircraft_id, log),
            )
            stats = runner.run(stop)
            bus_stats = bus.stats
        report_stop(runner, stats, bus_stats, link.counters, log, o.aircraft_id, console)  # the bus closed first
    finally:
        link.close()
        log.close()
        tlog.close()


def report_stop(
    runner: AgentRunner,
    stats: LoopStats,
    bus_stats: BusStats,
    counters: dict,
    log: FlightLog,
    aircraft_id: int,
    console: Console,
) -> None:
    """One line on stderr and a "stopped" event with the loop's and the bus's counts."""
    why = f" ({runner.stop_reason})" if runner.stop_reason else ""
    overrides = f", {runner.watch.overrides} pilot override(s)" if runner.watch.overrides else ""
    console.err(
        f"mission start: aircraft {aircraft_id} stopped{why}: {stats.ticks} ticks, deadlines met "
        f"{100 * stats.met_fraction:.2f}%, bus dropped {bus_stats.dropped or 0}{overrides}"
    )
    log.event(
        runner.last_time_s,
        "stopped",
        mode=runner.watch.mode,
        ticks=stats.ticks,
        missed=stats.missed,
        skipped=stats.skipped,
        late=stats.late,
        bus_dropped=bus_stats.dropped,
        link=counters,
    )
