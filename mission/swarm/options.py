"""What one `mission swarm` run is asked to do (:class:`SwarmOptions`), and the timeouts and
real-time priorities its children get from it."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from mission.agent.core import STALE_TIMEOUT_S
from mission.faults import Fault
from mission.linkemu import LinkSpec
from mission.realtime import MAX_PRIORITY, check_priority, require_permitted

STARTUP_TIMEOUT_S = 60.0
ROUTER_FAULTS = ("restart-router", "kill-router")  # these need a router per aircraft
# The agents all arm together (--wait-for-swarm) and the held vehicles start their clocks then,
# so everyone is normally heard within a few ticks; the formation timeout is only the backstop
# for a starved host, whose stall of h wall seconds looks like K*h vehicle seconds at time scale
# K. This is that allowance in wall seconds (the agent's own default is FORMATION_TIMEOUT_S).
FORMATION_STALL_WALL_S = 30.0
# Likewise the stale timeout: a host stall the harness tolerates, in wall seconds.
STALE_STALL_WALL_S = 0.25
VEHICLE_RT_ABOVE = 10  # a vehicle's SCHED_FIFO priority above its agent's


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
    # deployment's layout, docs/reference/bus.md, and the default): N-1 router processes and
    # N(N-1)/2 router links fewer, for large swarms on one machine. Not with hosts, bad links or
    # router faults.
    one_router: bool = False
    signing: bool = True  # a fresh MAVLink signing passphrase per run, for every vehicle and agent
    secure: bool = False  # mutual TLS + access control on the bus (mission.bus.secure), certs made per run
    monitor_port: int | None = None  # `mission monitor` on 127.0.0.1:PORT alongside (0: any free port)
    # SCHED_FIFO (mission.realtime): agents at this priority, vehicles VEHICLE_RT_ABOVE above them
    # (an autopilot on its own processor never waits for its companion computer); routers stay
    # on the normal scheduler (measured: a real-time router took twice the CPU and did worse).
    rt_priority: int | None = None

    @property
    def needs_relay(self) -> bool:
        """Router-to-router links through the link emulator: bad links, partitions, hosts."""
        return self.link is not None or any(f.action == "partition" for f in self.faults) or self.hosts is not None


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

    1.5 s, the agent's own default (``STALE_TIMEOUT_S``) — but at time scale K a host stall of h
    wall seconds (a starved process on a 2-core machine) looks like K*h vehicle seconds of
    silence, so the harness tolerates a 0.25 s stall: max(1.5, 0.25*K). Real aircraft fly at
    K = 1, i.e. 1.5 s.
    """
    if opts.stale_timeout_s is not None:
        return opts.stale_timeout_s
    return max(STALE_TIMEOUT_S, STALE_STALL_WALL_S * opts.time_scale)


def formation_timeout(opts: SwarmOptions) -> float:
    """The agents' formation timeout (vehicle seconds): FORMATION_STALL_WALL_S of host stall at
    the swarm's time scale (never less than at K = 1), unless the options set one."""
    if opts.formation_timeout_s is not None:
        return opts.formation_timeout_s
    return FORMATION_STALL_WALL_S * max(1.0, opts.time_scale)
