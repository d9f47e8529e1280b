"""Run a whole swarm on this machine: a router per host, per aircraft a vehicle and an agent process.

Topology (SPEC §13, :mod:`mission.swarm.mesh`): one zenoh router per aircraft host, the routers
meshed, each agent a client of its own host's router, so losing one aircraft's host loses only
that aircraft. With ``hosts``, a link emulator or a router fault each aircraft has its own
(emulated) host and router; otherwise they all share this host and its one router.
With ``hosts`` each aircraft's three processes run on their own emulated host (a network
namespace on a bridge when root, else a loopback address 127.0.0.x); with ``link`` or a
partition in the schedule the router-to-router links go through the link emulator.

Readiness is announced, never guessed: each router and each vehicle print one line saying where
they listen; an agent is ready when its liveliness token appears on the bus (it declares it only
once its vehicle is in GUIDED, armed, at speed). The run lasts ``duration`` *vehicle* seconds,
measured on the aircraft's own stamps as heard on the bus.
"""

from __future__ import annotations

import json
import math
import os
import random
import re
import secrets
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from mission.agent.core import STALE_TIMEOUT_S
from mission.bus import BusConfig, Plausibility, SwarmBus
from mission.faults import Fault
from mission.faults.inject import FaultInjector
from mission.hosts import Host, Hosts, make_hosts
from mission.hosts.loopback import LoopbackHosts
from mission.linkemu import LinkSpec
from mission.realtime import MAX_PRIORITY, check_priority, require_permitted
from mission.swarm.mesh import MeshPlan
from mission.swarm.procs import Child, SwarmError, spawn, stop_children, wait_first_line

STARTUP_TIMEOUT_S = 60.0
ROUTER_FAULTS = ("restart-router", "kill-router")  # these need a router per aircraft
# The agents all arm together (--wait-for-swarm) and the held vehicles start their clocks then,
# so everyone is normally heard within a few ticks; the formation timeout is only the backstop
# for a starved host, whose stall of h wall seconds looks like K*h vehicle seconds at time scale
# K. This is that allowance in wall seconds (the agent's own default is FORMATION_TIMEOUT_S).
FORMATION_STALL_WALL_S = 30.0
# Likewise the stale timeout: a host stall the harness tolerates, in wall seconds.
STALE_STALL_WALL_S = 0.25


@dataclass
class SwarmOptions:
    scenario_path: Path
    backend: str = "mock"
    time_scale: float = 1.0
    duration_s: float = 120.0
    log_dir: Path = Path("swarm-logs")
    roll_rate_dps: float | None = None
    vehicle_profile: str = "arduplane"  # `mission vehicle --profile`: arduplane | strict
    status: bool = False  # live table on stderr
    formation_timeout_s: float | None = None
    stale_timeout_s: float | None = None  # None: see stale_timeout()
    extra_agent_args: dict[int, list[str]] = field(default_factory=dict)
    hosts: str | None = None  # None: everything on 127.0.0.1; "auto" | "netns" | "loopback"
    link: LinkSpec | None = None  # router-to-router link impairment (needs the relay)
    faults: list[Fault] = field(default_factory=list)
    seed: int | None = None  # link emulator's random draws
    vehicles_per_process: int = 1  # mock vehicles served K to a process (one thread, serve_many)
    # One zenoh router for the whole swarm on this host, instead of one per aircraft meshed (the
    # deployment's layout, SPEC §13, and the default): N-1 router processes and N(N-1)/2 router
    # links fewer, for large swarms on one machine. Not with hosts, bad links or router faults.
    one_router: bool = False
    signing: bool = True  # a fresh MAVLink signing passphrase per run, for every vehicle and agent
    secure: bool = False  # mutual TLS + access control on the bus (mission.bus.secure), certs made per run
    monitor_port: int | None = None  # `mission monitor` on 127.0.0.1:PORT alongside (0: any free port)
    # SCHED_FIFO (mission.realtime): agents at this priority, vehicles VEHICLE_RT_ABOVE above them
    # (an autopilot on its own processor never waits for its companion computer); routers stay
    # on the normal scheduler (measured: a real-time router took twice the CPU and did worse).
    rt_priority: int | None = None


VEHICLE_RT_ABOVE = 10  # a vehicle's SCHED_FIFO priority above its agent's


def vehicle_rt_priority(agent_priority: int) -> int:
    """The vehicles' SCHED_FIFO priority for agents at ``agent_priority`` (1-98): above them."""
    return min(MAX_PRIORITY, agent_priority + VEHICLE_RT_ABOVE)


def require_swarm_rt(agent_priority: int) -> None:
    """Agents at ``agent_priority`` leave room above for their vehicles, and this machine grants
    SCHED_FIFO: asked before any child starts (each would fail on its own)."""
    require_permitted(check_priority(agent_priority, highest=MAX_PRIORITY - 1))
    require_permitted(vehicle_rt_priority(agent_priority))


def stale_timeout(opts: SwarmOptions) -> float:
    """The agents' stale-neighbour timeout (vehicle seconds) for a swarm on this machine.

    1.5 s as SPEC §7 says — but at time scale K a host stall of h wall seconds (a starved
    process on a 2-core machine) looks like K*h vehicle seconds of silence, so the harness
    tolerates a 0.25 s stall: max(1.5, 0.25*K). Real aircraft fly at K = 1, i.e. 1.5 s.
    """
    if opts.stale_timeout_s is not None:
        return opts.stale_timeout_s
    return max(STALE_TIMEOUT_S, STALE_STALL_WALL_S * opts.time_scale)


def formation_timeout(opts: SwarmOptions) -> float:
    """The agents' formation timeout (vehicle seconds): FORMATION_STALL_WALL_S of host stall at
    the swarm's time scale (never less than at K = 1)."""
    return FORMATION_STALL_WALL_S * max(1.0, opts.time_scale)


class Swarm:
    """Processes of one swarm. Use as a context manager: everything is stopped on exit."""

    def __init__(self, plan, opts: SwarmOptions):
        self.plan = plan
        self.opts = opts
        self.ids = [v.id for v in plan.vehicles]
        self.swarm_name = f"swarm{time.time_ns() % 10**9}"
        self.hosts: Hosts = LoopbackHosts([])
        self.mesh: MeshPlan | None = None
        self.relay: Child | None = None
        self.routers: dict[int, Child] = {}
        self.monitor: Child | None = None
        self.monitor_url = ""
        self.router_args: dict[int, list[str]] = {}
        self.vehicles: dict[int, Child] = {}
        self.agents: dict[int, Child] = {}
        self.vehicle_urls: dict[int, str] = {}
        self.bus_endpoint = ""
        self.observer: SwarmBus | None = None
        # Per aircraft: the stamp it was first heard at (the formation exchange publishes each
        # vehicle's state as it is held before arming), and the first stamp after that one: its
        # agent's control loop, whose first tick waits for a sample taken in after it began.
        self.held_time: dict[int, float] = {}
        self.first_time: dict[int, float] = {}
        self.last_time: dict[int, float] = {}
        self.ignored: set[int] = set()
        self.injector: FaultInjector | None = None
        self.fault_rows: list[dict] = []
        self.deployment = None
        self.client_config: Path | None = None
        self.signing_key_file: Path | None = None

    @property
    def router(self) -> Child | None:
        """The first aircraft's router (kept for callers of the single-router layout)."""
        return self.routers.get(self.ids[0]) if self.ids else None

    # -- start ----------------------------------------------------------------------------------

    def __enter__(self) -> Swarm:
        try:
            self.start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def _host(self, i: int):
        """The host to run aircraft ``i``'s processes on (None: this one, no wrapping)."""
        return self.hosts[i] if self.hosts.kind == "netns" else None

    def start(self) -> None:
        o = self.opts
        relay = o.link is not None or any(f.action == "partition" for f in o.faults) or o.hosts is not None
        if o.one_router and (relay or any(f.action in ROUTER_FAULTS for f in o.faults)):
            raise SwarmError(
                "one router for the swarm: not with --hosts, --link, a partition or a router fault "
                "(each needs a router per aircraft)"
            )
        if o.rt_priority is not None:
            require_swarm_rt(o.rt_priority)
        o.log_dir.mkdir(parents=True, exist_ok=True)
        if o.hosts is not None:
            self.hosts = make_hosts(self.ids, o.hosts).setup()
        else:
            self.hosts = Hosts()  # everything on this host's 127.0.0.1
            self.hosts.hosts = {i: Host(i, "127.0.0.1") for i in self.ids}
        shared = o.one_router
        self.mesh = MeshPlan.build(
            self.hosts, self.ids, self.swarm_name, o.time_scale, relay, secure=o.secure, shared=shared
        )
        if o.secure:
            from mission.bus.secure import make_deployment

            # A CA and per-host certificates for this run (SAN: each router's host address).
            self.deployment = make_deployment(
                self.plan.scenario,
                o.log_dir / "keys",
                {i: self.hosts[i].address for i in self.ids if self.hosts[i].address != "127.0.0.1"},
                swarm=self.swarm_name,
            )
        router_files, agent_files, client_file = self.mesh.write_configs(
            o.log_dir / "zenoh", self.deployment, self.hosts.ground_address
        )
        self.client_config = client_file
        if relay:
            self._start_relay(o.link or LinkSpec())
        for i in self.mesh.router_ids:
            r = self.mesh.routers[i]
            args = ["--zenoh-config", str(router_files[i])]
            for ep in r.listen:
                args += ["--listen", ep]
            for ep in r.peers:
                args += ["--peer-router", ep]
            self.router_args[i] = args
            self.routers[i] = spawn(f"router-{i}", "mission.cli.bus", args, o.log_dir, host=self._host(i))
        for i in self.mesh.router_ids:
            wait_first_line(self.routers[i], STARTUP_TIMEOUT_S, r"listening on")
        self.bus_endpoint = self.mesh.routers[self.ids[0]].client_endpoint
        vehicle_signing: list[str] = []
        agent_signing: list[str] = []
        if o.signing:
            self.signing_key_file = write_passphrase(o.log_dir / "signing.key")
            vehicle_signing = agent_signing = ["--signing-key", str(self.signing_key_file)]
        if o.monitor_port is not None:
            self.start_monitor(o.monitor_port)
        k = max(1, o.vehicles_per_process)
        if k > 1 and o.hosts is not None:
            raise SwarmError(
                "--vehicles-per-process > 1 cannot go with --hosts: each aircraft's vehicle is on its own host"
            )
        groups = [self.ids[n : n + k] for n in range(0, len(self.ids), k)]
        for group in groups:
            args = [
                "--scenario",
                str(o.scenario_path),
                *(a for i in group for a in ("--id", str(i))),
                "--backend",
                o.backend,
                "--mavlink",
                f"udpin:{self.hosts[group[0]].address}:0",
                "--time-scale",
                f"{o.time_scale:g}",
                "--hold-until-armed",
                "--tlog-dir",  # the vehicle's own .tlog (SPEC §11) beside the agents' logs
                str(o.log_dir),
                *vehicle_signing,
            ]
            if o.roll_rate_dps is not None and o.backend == "mock":
                args += ["--roll-rate", f"{o.roll_rate_dps:g}"]
            if o.vehicle_profile != "arduplane":
                args += ["--profile", o.vehicle_profile]
            if o.rt_priority is not None:
                args += ["--rt-priority", str(vehicle_rt_priority(o.rt_priority))]
            name = f"vehicle-{group[0]}" if len(group) == 1 else f"vehicles-{group[0]}-{group[-1]}"
            child = spawn(name, "mission.cli.vehicle", args, o.log_dir, host=self._host(group[0]))
            self.vehicles.update({i: child for i in group})
        # The observer judges the aircraft's clocks at the time scale (flown_s trusts them).
        self.observer = SwarmBus(
            BusConfig(
                swarm=self.swarm_name,
                connect=self._observer_endpoints(),
                zenoh_config=client_file,
                clock_rate=o.time_scale,
            ),
            plausibility=Plausibility.from_scenario(self.plan.scenario, clock_slack_s=stale_timeout(o)),
        ).open()
        for group in groups:
            for m in _readiness(self.vehicles[group[0]], len(group)):
                self.vehicle_urls[int(m.group(1))] = f"udpout:{m.group(2)}:{m.group(3)}"
        formation = o.formation_timeout_s if o.formation_timeout_s is not None else formation_timeout(o)
        for i in self.ids:
            args = [
                "--scenario",
                str(o.scenario_path),
                "--id",
                str(i),
                "--vehicle",
                self.vehicle_urls[i],
                "--bus",
                self.mesh.routers[i].client_endpoint,
                "--zenoh-config",
                str(agent_files[i]),
                "--swarm",
                self.swarm_name,
                "--log-dir",
                str(o.log_dir),
                "--formation-timeout",
                f"{formation:g}",
                "--stale-timeout",
                f"{stale_timeout(o):g}",
                "--wait-for-swarm",
                f"{STARTUP_TIMEOUT_S:g}",
                *agent_signing,
                *(["--rt-priority", str(o.rt_priority)] if o.rt_priority is not None else []),
                "--skip-preflight",  # simulated vehicles made from this scenario; see `mission preflight`
                *o.extra_agent_args.get(i, []),
            ]
            self.agents[i] = spawn(f"agent-{i}", "mission.cli.start", args, o.log_dir, host=self._host(i))
        self.wait_present(set(self.ids), STARTUP_TIMEOUT_S)
        if o.faults:
            self.injector = FaultInjector(self, o.faults, o.log_dir)

    def start_monitor(self, port: int) -> None:
        """`mission monitor` on this swarm's bus, with the scenario; ready when it prints its URL."""
        args = ["--bus", self.bus_endpoint, "--swarm", self.swarm_name, "--port", str(port)]
        args += ["--scenario", str(self.opts.scenario_path)]
        if self.client_config is not None:
            args += ["--zenoh-config", str(self.client_config)]
        self.monitor = spawn("monitor", "mission.cli.monitor", args, self.opts.log_dir)
        self.monitor_url = wait_first_line(self.monitor, STARTUP_TIMEOUT_S, r"(http://\S+)").group(1)

    def _observer_endpoints(self) -> tuple[str, ...]:
        """Every router, the ones no fault touches first: a client session uses the first it can
        reach and fails over to the others when that one goes."""
        touched = {f.id for f in self.opts.faults}
        order = sorted(self.ids, key=lambda i: (i in touched, self.ids.index(i)))
        return tuple(dict.fromkeys(self.mesh.routers[i].client_endpoint for i in order))  # each router once

    def _start_relay(self, link: LinkSpec) -> None:
        routes = [
            {"pair": list(r.pair), "proto": r.proto, "listen": r.listen_host, "target": list(r.target)}
            for r in self.mesh.routes
        ]
        seed = self.opts.seed if self.opts.seed is not None else random.SystemRandom().randrange(2**31)
        args = ["--link", str(link), "--time-scale", f"{self.opts.time_scale:g}", "--seed", str(seed)]
        args += ["--routes", json.dumps(routes)]
        self.relay = spawn("linkemu", "mission.linkemu", args, self.opts.log_dir, stdin=subprocess.PIPE)
        line = wait_first_line(self.relay, STARTUP_TIMEOUT_S, r"linkemu: ready (\[.*\])")
        self.mesh.connect_through_relay(json.loads(line.group(1)), self.hosts.ground_address)

    def relay_command(self, text: str) -> None:
        if self.relay is None or not self.relay.alive():
            raise SwarmError(f"link emulator not running: cannot {text}")
        self.relay.proc.stdin.write((text + "\n").encode())
        self.relay.proc.stdin.flush()

    def restart_router(self, i: int) -> float:
        """Start aircraft ``i``'s router again on the same endpoints; returns once it listens, with
        the monotonic time it said it was ready."""
        old = self.routers[i]
        stop_children([old], grace_s=1.0)
        self.routers[i] = spawn(
            f"router-{i}", "mission.cli.bus", self.router_args[i], self.opts.log_dir, host=self._host(i)
        )
        m = wait_first_line(self.routers[i], STARTUP_TIMEOUT_S, r"listening on.*?(?:monotonic ([\d.]+))?\]?$")
        return float(m.group(1)) if m.group(1) else time.monotonic()

    def vehicle_port(self, i: int) -> tuple[str, int]:
        _kind, host, port = self.vehicle_urls[i].split(":")
        return host, int(port)

    def wait_present(self, ids: set[int], timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if ids <= self.observer.alive_ids():
                return
            self.check_children()
            time.sleep(0.02)
        missing = sorted(ids - self.observer.alive_ids())
        raise SwarmError(f"agents {missing} did not join the bus within {timeout_s:g} s")

    def check_children(self, agents: bool = True) -> None:
        members = [*self.routers.values(), *self.vehicle_processes(), *(self.agents.values() if agents else ())]
        for child in [self.relay, *members]:
            if child is not None and not child.alive():
                raise SwarmError(f"{child.name} exited with code {child.proc.returncode}: {child.stderr_tail()}")

    # -- run ------------------------------------------------------------------------------------

    def flown_s(self) -> float:
        """Vehicle seconds flown under agent control by the aircraft that has flown least."""
        return self.flown_s_excluding(frozenset())

    def clock_s(self) -> float:
        """The swarm's vehicle time: the latest stamp heard from any aircraft (their clocks all
        start at arming, together)."""
        self._update_times()
        return max(self.last_time.values(), default=0.0)

    def _update_times(self) -> None:
        self.observer.poll()
        for i in self.ids:
            h = self.observer.latest(i)
            if h is not None:
                t = h.msg.time_s
                if t > self.held_time.setdefault(i, t):
                    self.first_time.setdefault(i, t)
                self.last_time[i] = max(self.last_time.get(i, -math.inf), t)

    def lost_ids(self) -> set[int]:
        """Aircraft taken out by a permanent fault (or whose agent died)."""
        lost = set()
        if self.injector is not None:
            lost |= {
                r.fault.id for r in self.injector.records if r.injected_at_s is not None and r.fault.ends_s is None
            }
        lost |= {i for i, c in self.agents.items() if not c.alive()}
        return lost

    def run_for(self, duration_s: float, status=None, ignore: set[int] = frozenset()) -> float:
        """Block until every aircraft has flown ``duration_s`` vehicle seconds; returns it.

        Aircraft in ``ignore``, those a fault has taken out for good, and those being faulted
        right now do not hold the clock back; an agent that dies on its own is reported lost and
        the run goes on without it (its flight log tells what happened)."""
        wall_limit = time.monotonic() + 3.0 * duration_s / self.opts.time_scale + 30.0
        last_status = 0.0
        reported: set[int] = set()
        while True:
            if self.injector is not None:
                self.injector.step(self.clock_s(), self.observer.alive_ids())
            skip = set(ignore) | self.ignored | self.lost_ids()
            flown = self.flown_s_excluding(skip)
            if flown >= duration_s:
                return flown
            if time.monotonic() > wall_limit:
                raise SwarmError(
                    f"the swarm flew only {flown:.1f} of {duration_s:g} s in the time allowed "
                    "(overloaded machine? try a lower --time-scale)"
                )
            for i, child in self.agents.items():
                if i not in ignore and i not in reported and not child.alive() and i not in self.ignored:
                    reported.add(i)
                    print(
                        f"mission swarm: aircraft {i} lost: {child.name} exited with code {child.proc.returncode}: "
                        f"{child.stderr_tail(2)}",
                        file=sys.stderr,
                        flush=True,
                    )
            if status is not None and time.monotonic() - last_status > 0.5:
                status(self, flown)
                last_status = time.monotonic()
            time.sleep(0.05)

    def flown_s_excluding(self, ignore: set[int]) -> float:
        """As :meth:`flown_s`, over the aircraft not in ``ignore`` (e.g. one killed on purpose)."""
        self._update_times()
        worst = math.inf
        for i in self.ids:
            if i in ignore:
                continue
            if i not in self.first_time:
                return 0.0
            worst = min(worst, self.last_time[i] - self.first_time[i])
        return 0.0 if worst == math.inf else worst

    # -- stop -----------------------------------------------------------------------------------

    def stop(self) -> None:
        """Agents first (they close their logs), then vehicles, routers, the link emulator and
        the hosts; each process by pid."""
        if self.injector is not None:
            self.fault_rows = self.injector.finish()
        if self.observer is not None:
            self.observer.close()
            self.observer = None
        stop_children(list(self.agents.values()))
        stop_children(self.vehicle_processes())
        stop_children([c for c in (self.monitor, *self.routers.values()) if c is not None])
        stop_children([self.relay] if self.relay is not None else [])
        self.hosts.remove()

    def vehicle_processes(self) -> list[Child]:
        """Each vehicle process once (with --vehicles-per-process K, one serves K aircraft)."""
        return list({id(c): c for c in self.vehicles.values()}.values())

    def pids(self) -> list[int]:
        members = [self.relay, self.monitor, *self.routers.values(), *self.vehicle_processes(), *self.agents.values()]
        return [c.pid for c in members if c is not None]


_VEHICLE_READY = r"system (\d+) .*udpin:([\d.]+):(\d+)"


def _readiness(child: Child, n: int) -> list[re.Match]:
    """The ``n`` readiness lines of a vehicle process (one per vehicle it serves). It prints them
    together once every endpoint is bound, so after the first the rest are already on their way
    (or the pipe closes): a plain readline, not select, which cannot see Python's read buffer."""
    first = wait_first_line(child, STARTUP_TIMEOUT_S, _VEHICLE_READY)
    out = [first]
    for _ in range(n - 1):
        line = child.proc.stdout.readline().decode(errors="replace").strip()
        m = re.search(_VEHICLE_READY, line)
        if m is None:
            raise SwarmError(f"{child.name}: expected a readiness line, got {line!r}: {child.stderr_tail()}")
        out.append(m)
    return out


def write_passphrase(path: Path) -> Path:
    """A fresh random MAVLink signing passphrase in ``path`` (owner-only), as MAVProxy users type one."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w", encoding="ascii") as fh:
        fh.write(secrets.token_urlsafe(32) + "\n")
    return path


def status_table(plan):
    """A status printer for :meth:`Swarm.run_for`: one table on stderr, redrawn in place."""
    tx, ty = plan.scenario.world.target_m
    omega = {
        v.id: v.orbit_direction * plan.scenario.vehicle(v.id).speed_mps / v.orbit_radius
        for v in plan.vehicles
        if v.role == "leader"
    }
    drawn = [0]

    def show(swarm: Swarm, flown: float) -> None:
        lines = [
            f"t = {flown:7.1f} s (vehicle time)  swarm {swarm.swarm_name}",
            f"{'id':>3} {'role':8} {'out':>4} {'root':>4} {'dist m':>9} {'expect m':>9} {'rate':>8} {'sat':>4} {'pilot':>8}",
        ]
        for v in plan.vehicles:
            h = swarm.observer.latest(v.id)
            if h is None:
                lines.append(f"{v.id:>3} {v.role:8} {'(not heard)':>20}")
                continue
            m = h.msg
            spec = plan.scenario.vehicle(v.id)
            w = omega.get(m.root_leader) if m.root_leader is not None else None
            exp = "-" if w is None else f"{(v.orbit_radius if v.role == 'leader' else spec.speed_mps / abs(w)):9.1f}"
            lo, hi = spec.turn_rate_limits
            sat = "yes" if (m.turn_rate_radps <= 0.99 * lo or m.turn_rate_radps >= 0.99 * hi) else ""
            lines.append(
                f"{v.id:>3} {v.role:8} {m.out_neighbour or '-':>4} {m.root_leader or '-':>4} "
                f"{math.hypot(m.x_m - tx, m.y_m - ty):9.1f} {exp:>9} {m.turn_rate_radps:8.3f} {sat:>4} "
                f"{'OVERRIDE' if m.pilot_override else '':>8}"
            )
        out = (f"\x1b[{drawn[0]}F" if drawn[0] else "") + "\n".join(line + "\x1b[K" for line in lines) + "\n"
        sys.stderr.write(out)
        sys.stderr.flush()
        drawn[0] = len(lines)

    return show
