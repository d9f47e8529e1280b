"""AgentParams for tests of the agent's core: a two-aircraft swarm's follower 2 unless told
otherwise (unit gains, ±1 rad/s, 20 Hz, everyone sensed); ``leader_params`` for a leader."""

from mission.agent.core import AgentParams


def agent_params(**changes) -> AgentParams:
    fields = dict(
        id=2,
        role="follower",
        order={1: 0, 2: 1},
        graph="nearest-connected",
        c1=1.0,
        c2=1.0,
        u_min=-1.0,
        u_max=1.0,
        rate_hz=20.0,
        sense=lambda *_: True,
    )
    return AgentParams(**{**fields, **changes})


def leader_params(**changes) -> AgentParams:
    orbit = dict(id=1, role="leader", target_m=(0.0, 0.0), orbit_radius_m=50.0, orbit_direction=1)
    return agent_params(**{**orbit, **changes})
