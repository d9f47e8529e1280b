"""Run a whole swarm on this machine: a router per host, per aircraft a vehicle and an agent process.

Topology (:mod:`mission.swarm.mesh`, docs/reference/bus.md): one zenoh router per aircraft
host, the routers meshed, each agent a client of its own host's router, so losing one aircraft's
host loses only that aircraft. With ``hosts``, a link emulator or a router fault each aircraft has its own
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
import secrets
import subprocess
import sys
import time
from pathlib import Path

from mission.bus import BusConfig, Plausibility, SwarmBus
from mission.faults.inject import FaultInjector
from mission.hosts import Host, Hosts, make_hosts
from mission.hosts.loopback import LoopbackHosts
from mission.linkemu import LinkSpec
from mission.plan import Plan
from mission.swarm.commands import (
    AgentPlace,
    ChildCommand,
    agent_command,
    monitor_command,
    needs_vehicle_control,
    relay_command,
    router_command,
    vehicle_command,
)
from mission.swarm.mesh import MeshPlan
from mission.swarm.options import (
    ROUTER_FAULTS,
    STARTUP_TIMEOUT_S,
    SwarmOptions,
    formation_timeout,
    require_swarm_rt,
    stale_timeout,
)
from mission.swarm.procs import Child, SwarmError, readiness, spawn, stop_children, wait_first_line

# What `mission vehicle` prints once per aircraft it serves, when its endpoint is bound.
VEHICLE_READY = r"system (\d+) .*udpin:([\d.]+):(\d+)"


class Swarm:
    """Processes of one swarm. Use as a context manager: everything is stopped on exit."""

    def __init__(self, plan: Plan, opts: SwarmOptions):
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
        self.router_commands: dict[int, ChildCommand] = {}
        self.vehicles: dict[int, Child] = {}
        self.agents: dict[int, Child] = {}
        self.agent_commands: dict[int, ChildCommand] = {}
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
        """Routers, then vehicles, then agents, each waited for; raises SwarmError on the first
        child that fails (the caller's ``with`` stops what did start)."""
        o = self.opts
        self._check_layout()
        o.log_dir.mkdir(parents=True, exist_ok=True)
        self._make_hosts()
        router_files, agent_files, client_file = self._write_bus_configs()
        self.client_config = client_file
        if o.needs_relay:
            self._start_relay(o.link or LinkSpec())
        self._start_routers(router_files)
        if o.signing:
            self.signing_key_file = write_passphrase(o.log_dir / "signing.key")
        if o.monitor_port is not None:
            self.start_monitor(o.monitor_port)
        groups = self._start_vehicles()
        self._open_observer(client_file)
        for group in groups:
            for m in readiness(self.vehicles[group[0]], len(group), VEHICLE_READY, STARTUP_TIMEOUT_S):
                self.vehicle_urls[int(m.group(1))] = f"udpout:{m.group(2)}:{m.group(3)}"
        self._start_agents(agent_files)
        self.wait_present(set(self.ids), STARTUP_TIMEOUT_S)
        if o.faults:
            self.injector = FaultInjector(self, o.faults, o.log_dir)

    def _check_layout(self) -> None:
        check_layout(self.opts)

    def _make_hosts(self) -> None:
        o = self.opts
        if o.hosts is not None:
            self.hosts = make_hosts(self.ids, o.hosts).setup()
        else:
            self.hosts = Hosts()  # everything on this host's 127.0.0.1
            self.hosts.hosts = {i: Host(i, "127.0.0.1") for i in self.ids}

    def _write_bus_configs(self) -> tuple[dict[int, Path], dict[int, Path], Path]:
        """The mesh plan, the run's certificates when secure, and every zenoh config file:
        (router files, agent files, the ground client's file)."""
        o = self.opts
        self.mesh = MeshPlan.build(
            self.hosts, self.ids, self.swarm_name, o.time_scale, o.needs_relay, secure=o.secure, shared=o.one_router
        )
        if o.secure:
            from mission.bus.secure import make_deployment

            # A CA and per-host certificates for this run (SAN: each router's host address).
            # No ca.key on disk: the CA signs this run's certificates in memory and is then gone,
            # so a log directory never holds a key that could issue more.
            self.deployment = make_deployment(
                self.plan.scenario,
                o.log_dir / "keys",
                {i: self.hosts[i].address for i in self.ids if self.hosts[i].address != "127.0.0.1"},
                swarm=self.swarm_name,
                keep_ca_key=False,
            )
        return self.mesh.write_configs(o.log_dir / "zenoh", self.deployment, self.hosts.ground_address)

    def _spawn(self, name: str, command: ChildCommand, host_of: int | None = None, **kwargs) -> Child:
        host = self._host(host_of) if host_of is not None else None
        return spawn(name, command.module, command.argv(), self.opts.log_dir, host=host, **kwargs)

    def _start_routers(self, router_files: dict[int, Path]) -> None:
        for i in self.mesh.router_ids:
            r = self.mesh.routers[i]
            self.router_commands[i] = router_command(
                router_files[i], list(r.listen), list(r.peers), insecure=self.deployment is None
            )
            self.routers[i] = self._spawn(f"router-{i}", self.router_commands[i], i)
        for i in self.mesh.router_ids:
            wait_first_line(self.routers[i], STARTUP_TIMEOUT_S, r"listening on")
        self.bus_endpoint = self.mesh.routers[self.ids[0]].client_endpoint

    def _start_vehicles(self) -> list[list[int]]:
        """Vehicle processes, K aircraft each (--vehicles-per-process); returns the groups."""
        k = max(1, self.opts.vehicles_per_process)
        groups = [self.ids[n : n + k] for n in range(0, len(self.ids), k)]
        for group in groups:
            command = vehicle_command(self.opts, group, self.hosts[group[0]].address, self.signing_key_file)
            name = f"vehicle-{group[0]}" if len(group) == 1 else f"vehicles-{group[0]}-{group[-1]}"
            stdin = subprocess.PIPE if needs_vehicle_control(self.opts) else subprocess.DEVNULL
            child = self._spawn(name, command, group[0], stdin=stdin)
            self.vehicles.update({i: child for i in group})
        return groups

    def _open_observer(self, client_file: Path) -> None:
        # The observer judges the aircraft's clocks at the time scale (flown_s trusts them).
        self.observer = SwarmBus(
            BusConfig(
                swarm=self.swarm_name,
                connect=self._observer_endpoints(),
                zenoh_config=client_file,
                clock_rate=self.opts.time_scale,
                trust_dir=None if self.deployment is None else self.deployment.monitor_dir,
            ),
            plausibility=Plausibility.from_scenario(self.plan.scenario, clock_slack_s=stale_timeout(self.opts)),
        ).open()

    def _start_agents(self, agent_files: dict[int, Path]) -> None:
        o = self.opts
        for i in self.ids:
            place = AgentPlace(
                i, self.vehicle_urls[i], self.mesh.routers[i].client_endpoint, agent_files[i], self.swarm_name
            )
            command = agent_command(
                o, place, formation_timeout(o), stale_timeout(o), self.signing_key_file, self._trust_dir(i)
            )
            self.agent_commands[i] = command
            self.agents[i] = self._spawn(f"agent-{i}", command, i)

    def restart_agent(self, i: int) -> None:
        """Start aircraft ``i``'s agent again with its first command (the ``restart-agent``
        fault): `mission start` on a vehicle already flying skips the formation exchange and
        runs its start sequence (docs/reference/px4.md#how-the-agent-flies-px4)."""
        old = self.agents.get(i)
        if old is not None:
            stop_children([old], grace_s=1.0)
        self.agents[i] = self._spawn(f"agent-{i}", self.agent_commands[i], i)

    def start_monitor(self, port: int) -> None:
        """`mission monitor` on this swarm's bus, with the scenario; ready when it prints its URL."""
        command = monitor_command(
            self.bus_endpoint, self.swarm_name, port, self.opts.scenario_path, self.client_config, self._trust_dir(None)
        )
        self.monitor = self._spawn("monitor", command)
        self.monitor_url = wait_first_line(self.monitor, STARTUP_TIMEOUT_S, r"(http://\S+)").group(1)

    def _trust_dir(self, aircraft_id: int | None) -> Path | None:
        """The trust directory (signed state) of an agent, or the monitor's (``aircraft_id`` None);
        None for a run without keys (`mission swarm --insecure`): its children are then told
        ``--insecure``."""
        if self.deployment is None:
            return None
        return self.deployment.monitor_dir if aircraft_id is None else self.deployment.host_dir(aircraft_id)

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
        command = relay_command(str(link), self.opts.time_scale, seed, routes)
        self.relay = self._spawn("linkemu", command, stdin=subprocess.PIPE)
        line = wait_first_line(self.relay, STARTUP_TIMEOUT_S, r"linkemu: ready (\[.*\])")
        self.mesh.connect_through_relay(json.loads(line.group(1)), self.hosts.ground_address)

    def relay_command(self, text: str) -> None:
        if self.relay is None or not self.relay.alive():
            raise SwarmError(f"link emulator not running: cannot {text}")
        self.relay.proc.stdin.write((text + "\n").encode())
        self.relay.proc.stdin.flush()

    def vehicle_control(self, i: int, line: str) -> None:
        """One control line to aircraft ``i``'s vehicle process (:mod:`mission.faults.vehicle_control`)."""
        stdin = self.vehicles[i].proc.stdin
        if stdin is None:
            raise SwarmError(f"vehicle {i} takes no control lines (no vehicle fault in the schedule)")
        stdin.write((line + "\n").encode())
        stdin.flush()

    def restart_router(self, i: int) -> float:
        """Start aircraft ``i``'s router again on the same endpoints; returns once it listens, with
        the monotonic time it said it was ready."""
        old = self.routers[i]
        stop_children([old], grace_s=1.0)
        self.routers[i] = self._spawn(f"router-{i}", self.router_commands[i], i)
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


def write_passphrase(path: Path) -> Path:
    """A fresh random MAVLink signing passphrase in ``path`` (owner-only), as MAVProxy users type one."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w", encoding="ascii") as fh:
        fh.write(secrets.token_urlsafe(32) + "\n")
    return path


def check_layout(o: SwarmOptions) -> None:
    """Refuse, before anything starts (or is designed), what these options cannot run together."""
    if o.one_router and (o.needs_relay or any(f.action in ROUTER_FAULTS for f in o.faults)):
        raise SwarmError(
            "one router for the swarm: not with --hosts, --link, a partition or a router fault "
            "(each needs a router per aircraft)"
        )
    if o.vehicles_per_process > 1 and o.hosts is not None:
        raise SwarmError(
            "--vehicles-per-process > 1 cannot go with --hosts: each aircraft's vehicle is on its own host"
        )
    if o.rt_priority is not None:
        require_swarm_rt(o.rt_priority)
