"""Out-neighbour choice from what an aircraft hears: the graph rules of docs/guides/guidance.md, distributed.

Pure: no I/O, no clocks. Inputs are the aircraft's own position and the latest state of every
peer it hears (position, role, hops to a leader), plus a sensing model (who can sense whom).

``nearest``: the paper's rule, the nearest sensed aircraft (ties: lower scenario index).

``nearest-connected``: a follower may only take an aircraft that advertises a path to a leader
(``hops`` is not None in its state message). The central planner grows this graph Prim-style
(:func:`mission.guidance.graph.nearest_connected_graph`): the globally shortest edge from an
unconnected follower to a connected aircraft is added first. The distributed form here gives the
same graph: every unconnected follower computes its own *offer* (distance to the nearest
connected aircraft it senses) and the offers of the other unconnected followers it hears (their
positions come over the bus, their sensing from the shared mission file), and commits only when
its own offer is the smallest (ties: lower scenario index). Committing publishes a path (hops),
which lowers other followers' offers on the next round, exactly like one Prim step.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

NEAREST = "nearest"
NEAREST_CONNECTED = "nearest-connected"


@dataclass(frozen=True)
class Peer:
    """What is known of one aircraft for neighbour choice. ENU metres."""

    id: int
    role: str
    x_m: float
    y_m: float
    hops: int | None  # hops to a leader it advertises (0 leader, None no path)
    out_neighbour: int | None

    @property
    def connected(self) -> bool:
        return self.hops is not None


SenseFn = Callable[[int, tuple[float, float], int, tuple[float, float]], bool]
"""``sense(i, pos_i, j, pos_j)``: can aircraft i (at pos_i) sense aircraft j (at pos_j)?"""


@dataclass(frozen=True)
class Choice:
    """The outcome of one evaluation. ``neighbour`` None = do not commit yet; ``why`` says why."""

    neighbour: int | None
    distance_m: float
    why: str


def _dist(a: Peer, b: Peer) -> float:
    return math.hypot(a.x_m - b.x_m, a.y_m - b.y_m)


def _pos(p: Peer) -> tuple[float, float]:
    return (p.x_m, p.y_m)


def _offer(
    who: Peer, candidates: list[Peer], sense: SenseFn, order: Mapping[int, int], exclude_back: bool
) -> tuple[float, int, Peer] | None:
    """Nearest candidate ``who`` senses, as (distance, scenario index, peer), or None.

    Only aircraft of the scenario (keys of ``order``) are candidates: an id the mission file does
    not list can never be chosen, whatever it claims (the bus drops those too; this is the rule,
    not a fallback)."""
    best = None
    for c in candidates:
        if c.id == who.id or c.id not in order or (exclude_back and c.out_neighbour == who.id):
            continue
        if not sense(who.id, _pos(who), c.id, _pos(c)):
            continue
        key = (_dist(who, c), order[c.id], c)
        if best is None or key[:2] < best[:2]:
            best = key
    return best


def choose_nearest(me: Peer, peers: Mapping[int, Peer], sense: SenseFn, order: Mapping[int, int]) -> Choice:
    """The paper's rule: nearest sensed aircraft, connected or not."""
    best = _offer(me, list(peers.values()), sense, order, exclude_back=False)
    if best is None:
        return Choice(None, math.inf, "senses nobody it hears")
    return Choice(best[2].id, best[0], f"nearest sensed aircraft ({best[0]:.1f} m)")


def choose_nearest_connected(
    me: Peer, peers: Mapping[int, Peer], sense: SenseFn, order: Mapping[int, int], wait_for_order: bool = True
) -> Choice:
    """Distributed Prim step for an unconnected follower ``me`` (see the module docstring).

    ``wait_for_order`` False skips the global ordering (used after a wait timed out, or when
    views disagree): commit to the nearest connected aircraft now.
    """
    everyone = dict(peers)
    everyone[me.id] = me
    connected = [p for p in everyone.values() if p.connected and p.id != me.id]
    mine = _offer(me, connected, sense, order, exclude_back=True)
    if mine is None:
        return Choice(None, math.inf, "senses no aircraft with a path to a leader")
    my_key = (mine[0], order[me.id])  # ``me`` is an aircraft of the scenario (its agent's own id)
    if wait_for_order:
        for k in everyone.values():
            # Unconnected followers of the scenario only: an unknown id cannot make us wait.
            if k.id == me.id or k.id not in order or k.role != "follower" or k.connected:
                continue
            theirs = _offer(k, connected, sense, order, exclude_back=True)
            if theirs is not None and (theirs[0], order[k.id]) < my_key:
                return Choice(None, mine[0], f"waiting: follower {k.id} has the shorter edge ({theirs[0]:.1f} m)")
    return Choice(mine[2].id, mine[0], f"nearest sensed aircraft with a path to a leader ({mine[0]:.1f} m)")


def sensing_model(scenario) -> SenseFn:
    """The scenario's sensing rule (docs/reference/scenario.md): explicit ``senses`` lists, else within
    ``sensing_range``."""
    explicit = {v.id: (None if v.senses is None else frozenset(v.senses)) for v in scenario.vehicles}
    reach = scenario.guidance.sensing_range_m

    def sense(i: int, pos_i, j: int, pos_j) -> bool:
        if i == j:
            return False
        listed = explicit.get(i)
        if listed is not None:
            return j in listed
        return math.hypot(pos_i[0] - pos_j[0], pos_i[1] - pos_j[1]) <= reach

    return sense
