"""Synchronous rounds of several AgentCores exchanging states: the bus without a network."""

from mission.agent.core import AgentCore, OwnState, PeerState


def run_rounds(
    cores: dict[int, AgentCore],
    positions: dict[int, tuple[float, float]],
    rounds: int,
    period_s: float = 0.05,
    drop: set[int] = frozenset(),
    start_round: int = 0,
    states=None,
    hears=None,
):
    """Step every core ``rounds`` times with stationary positions; each sees the others' states
    of the previous round (only those ``hears(core)`` names, if it names any: what a narrow
    subscription delivers). Returns (last commands by id, published states by id)."""
    states = dict(states or {})
    commands = {}
    seq = {i: start_round for i in cores}
    for r in range(start_round, start_round + rounds):
        t = r * period_s
        new_states = {}
        for i, core in cores.items():
            x, y = positions[i]
            own = OwnState(t, x, y, 0.0, 20.0, 0.0)
            only = hears(core) if hears is not None else None
            heard = {j: s for j, s in states.items() if j != i and j not in drop and (only is None or j in only)}
            cmd = core.step(own, heard)
            commands[i] = cmd
            seq[i] += 1
            new_states[i] = PeerState(
                i, core.p.role, t, x, y, 0.0, 20.0, 0.0, cmd.out_neighbour, cmd.hops, cmd.root_leader, seq[i]
            )
        states = {i: s for i, s in new_states.items() if i not in drop}
    return commands, states
