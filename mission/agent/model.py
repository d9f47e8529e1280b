"""The agent's data: its fixed parameters, the states it steps on and the command it returns.

Plain frozen dataclasses, no behaviour beyond derived properties; :mod:`mission.agent.core`
decides, :mod:`mission.agent.runner` moves them between the link, the bus and the core. Units:
radians, metres, seconds, on each aircraft's own vehicle clock (docs/reference/bus.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

from mission.agent.neighbours import SenseFn
from mission.agent.safehold import HOLD_TIMEOUT_S
from mission.agent.wind_steer import WindSteerParams, wind_steer_params

if TYPE_CHECKING:
    from mission.bus.message import Role
    from mission.plan import Plan

# Defaults of the agent's timeouts, in vehicle seconds (docs/reference/scenario.md). ``mission start`` offers
# them as its option defaults; ``mission swarm`` widens them for time-scaled runs on a host.
STALE_TIMEOUT_S = 1.5  # drop an out-neighbour not heard for this long
FORMATION_TIMEOUT_S = 10.0  # choose from those heard if not every aircraft has been by then
# After dropping an out-neighbour, wait this long before choosing again, so that our old
# in-neighbours hear that we have no path (and do not look like a way to a leader to us): five
# state messages at 20 Hz; at 20% loss all five are lost with probability 3e-4, and a loop that
# forms anyway is broken by the hop-count check. Stale timeout + hold-down + a tick stays < 2 s.
HOLDDOWN_S = 0.25


@dataclass(frozen=True)
class OwnState:
    """Own telemetry. ENU m, heading CCW from east (rad), turn rate + left (rad/s), vehicle time (s)."""

    time_s: float
    x_m: float
    y_m: float
    gamma_rad: float
    speed_mps: float
    turn_rate_radps: float
    ground_speed_mps: float | None = None  # in wind: GPS ground speed (gamma_rad is the course)
    heading_rad: float | None = None  # in wind: the air heading (ATTITUDE yaw), CCW from east


@dataclass(frozen=True)
class PeerState:
    """The latest state message heard from a peer (fields as in ``mission.bus.StateMessage``)."""

    id: int
    role: Role
    time_s: float
    x_m: float
    y_m: float
    gamma_rad: float
    speed_mps: float
    turn_rate_radps: float
    out_neighbour: int | None
    hops: int | None
    root_leader: int | None
    seq: int
    nonce: int = 0  # the sender's session (a new one: it restarted)
    course_rad: float | None = None  # in wind (mission.bus.StateMessage): course over ground
    ground_speed_mps: float | None = None


@dataclass(frozen=True)
class AgentParams:
    """Everything fixed for one aircraft's agent. Radians, metres, seconds; ``order`` maps every
    scenario id to its index (the graph rules' tie-break)."""

    id: int
    role: Role
    order: Mapping[int, int]
    graph: str
    c1: float
    c2: float
    u_min: float
    u_max: float
    rate_hz: float
    sense: SenseFn
    fixed_out: int | None = None
    fixed_edges: Mapping[int, int] = field(default_factory=dict)  # every aircraft's fixed out-neighbour, by id
    leaders: frozenset[int] = frozenset()  # the scenario's leaders (for the snapshot's tree; empty: no tree)
    target_m: tuple[float, float] | None = None  # leaders only
    orbit_radius_m: float | None = None  # leaders only
    orbit_direction: int | None = None  # leaders only, +1 CCW / -1 CW
    stale_s: float = STALE_TIMEOUT_S
    formation_timeout_s: float = FORMATION_TIMEOUT_S
    order_timeout_s: float = 1.0
    tree_level_s: float = 0.25  # the snapshot tree's wait: order_timeout_s + this per level of our depth
    holddown_s: float = HOLDDOWN_S
    hold_timeout_s: float = HOLD_TIMEOUT_S  # safe hold this long -> the vehicle's failsafe (safehold.py)
    wind: WindSteerParams | None = None  # the ground-frame law's hold (None: still air, today's law)

    @property
    def is_leader(self) -> bool:
        return self.role == "leader"

    @property
    def period_s(self) -> float:
        return 1.0 / self.rate_hz


def _agent_graph(rule: str) -> str:
    """The rule the agent runs: a "fastest-certified" tree is decided before flight (it needs the
    certificates), so the agents fly it as fixed edges under the connected rule."""
    return "nearest-connected" if rule == "fastest-certified" else rule


def _fixed_edges(plan, designed: bool) -> dict[int, int]:
    """Every aircraft's fixed out-neighbour by id: the scenario's, or the designed tree's."""
    if designed:
        return {v.id: v.out_neighbour for v in plan.vehicles if v.out_neighbour is not None}
    return {v.id: v.out_neighbour for v in plan.scenario.vehicles if v.out_neighbour is not None}


def params_from_plan(plan: Plan, vehicle_id: int, **overrides: Any) -> AgentParams:
    """Agent parameters of ``vehicle_id`` from a plan: its own limits, its gains (own or uniform),
    the graph rule, the sensing model; the target and orbit only for a leader. The plan's graph
    is *not* used, except under "fastest-certified" (flown as the plan's fixed edges)."""
    from mission.agent.neighbours import sensing_model

    scenario = plan.scenario
    spec = scenario.vehicle(vehicle_id)
    vp = plan.vehicle(vehicle_id)
    leader = spec.is_leader
    designed = scenario.guidance.graph == "fastest-certified"
    c1, c2 = plan.gains_of(vehicle_id)
    return AgentParams(
        id=vehicle_id,
        role=cast("Role", spec.role),  # the loader admits only these (mission/scenario/raw.py)
        order={v.id: k for k, v in enumerate(scenario.vehicles)},
        graph=_agent_graph(scenario.guidance.graph),
        c1=c1,
        c2=c2,
        u_min=spec.turn_rate_limits[0],
        u_max=spec.turn_rate_limits[1],
        rate_hz=scenario.guidance.rate_hz,
        sense=sensing_model(scenario),
        fixed_out=vp.out_neighbour if designed else spec.out_neighbour,
        fixed_edges=_fixed_edges(plan, designed),
        leaders=frozenset(v.id for v in scenario.vehicles if v.is_leader),
        target_m=(float(scenario.world.target_m[0]), float(scenario.world.target_m[1])) if leader else None,
        orbit_radius_m=vp.orbit_radius if leader else None,
        orbit_direction=vp.orbit_direction if leader else None,
        wind=wind_steer_params(scenario, spec),
        **overrides,
    )


@dataclass(frozen=True)
class Command:
    """One control tick's output. ``u_cmd`` saturated turn rate (rad/s, + left), ``bank_rad`` the
    bank it maps to (+ right wing down), ``events`` the 'why' lines of this tick."""

    time_s: float
    u_cmd: float
    u_demand: float
    bank_rad: float
    saturated: bool
    out_neighbour: int | None
    hops: int | None
    root_leader: int | None
    neighbour_time_s: float | None  # the neighbour state's own stamp that this command used
    neighbour_seq: int | None
    phase: float | None  # leaders: 0 join, 1 hold
    events: tuple[str, ...] = ()
    steer: bool = True  # False: send no setpoint (a long safe hold handed over to the vehicle's failsafe)
    airspeed_mps: float | None = None  # in wind (ground mode): the ground-speed hold's airspeed setpoint
    # In wind (ground mode): the course error (rad) the course hold flew out this tick (0 in a
    # safe hold's plain orbit); None without the ground-frame law (still air, air mode, no course).
    course_error_rad: float | None = None
