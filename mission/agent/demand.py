"""The turn-rate demand of one tick: the guidance law on one aircraft's plain floats.

The leader flies the law against the target (its join/hold phase advanced first); a follower
flies it against its out-neighbour, whose broadcast state is first brought to now along its
current turn. Pure: no I/O, no clocks of its own.
"""

from __future__ import annotations

import math

from mission.agent.model import AgentParams, OwnState, PeerState
from mission.guidance import demand, leader
from mission.guidance.rebind import scalar

# The guidance's own functions, run on this aircraft's plain floats (mission.guidance.rebind):
# numpy ufuncs on scalars were most of the control step's CPU.
turn_demand = scalar(demand.turn_demand)
leader_next_phase_unit = scalar(leader.leader_next_phase_unit)


def law_speed(p: AgentParams, own: OwnState) -> float:
    """The leader's feed-forward speed: its scenario speed under the ground-frame law (the wind
    steer flies the law's course rate at the ground speed it gets, mission.guidance.wind.path_rate),
    else airspeed."""
    if p.wind is not None and own.ground_speed_mps is not None:
        return p.wind.ground_speed_mps
    return own.speed_mps


def leader_demand(p: AgentParams, phase: float, own: OwnState) -> tuple[float, float]:
    """``(next phase, turn-rate demand rad/s)`` of a leader in ``phase`` (0 join, 1 hold) at ``own``."""
    if p.target_m is None or p.orbit_radius_m is None or p.orbit_direction is None:
        raise ValueError(f"aircraft {p.id}: a leader needs target_m, orbit_radius_m and orbit_direction")
    tx, ty = p.target_m
    speed = law_speed(p, own)
    c, s = math.cos(own.gamma_rad), math.sin(own.gamma_rad)
    phase = float(
        leader_next_phase_unit(
            phase,
            own.x_m,
            own.y_m,
            own.gamma_rad,
            c,
            s,
            speed,
            tx,
            ty,
            p.orbit_radius_m,
            p.orbit_direction,
            p.u_min,
            p.u_max,
        )
    )
    u = float(
        turn_demand(
            True,
            phase,
            own.x_m,
            own.y_m,
            own.gamma_rad,
            c,
            s,
            speed,
            own.x_m,
            own.y_m,
            own.gamma_rad,
            p.c1,
            p.c2,
            tx,
            ty,
            p.orbit_radius_m,
            p.orbit_direction,
            p.u_min,
            p.u_max,
        )
    )
    return phase, u


def follower_demand(p: AgentParams, own: OwnState, nb: PeerState, age_s: float) -> float:
    """Turn-rate demand (rad/s) of a follower at ``own`` on out-neighbour ``nb``, whose state is
    ``age_s`` own seconds old: brought to now along its current turn, the bearing a sensor on
    this aircraft would measure now, not one message period ago."""
    gamma_j = nb.gamma_rad + nb.turn_rate_radps * age_s
    mid = nb.gamma_rad + 0.5 * nb.turn_rate_radps * age_s
    # In wind the neighbour moves at its ground speed (an older peer sends none: its airspeed).
    ground = nb.ground_speed_mps if p.wind is not None else None
    v_j = nb.speed_mps if ground is None else ground
    xj = nb.x_m + v_j * age_s * math.cos(mid)
    yj = nb.y_m + v_j * age_s * math.sin(mid)
    g = own.gamma_rad
    # Followers have no target (docs/guides/guidance.md): the seam's target arguments are unused for them.
    return float(
        turn_demand(
            False, 0.0, own.x_m, own.y_m, g, math.cos(g), math.sin(g), own.speed_mps, xj, yj, gamma_j,
            p.c1, p.c2, 0.0, 0.0, 1.0, 1.0, -1.0, 1.0,
        )
    )  # fmt: skip
