"""Our edge of the formation snapshot's nearest-connected tree, computed before arming.

All agents hold the same snapshot (start positions exchanged before arming,
:mod:`mission.agent.formation`) and the same mission file, so each computes the same tree
(:func:`mission.guidance.graph.nearest_connected_graph`, as ``mission sim``), and each waits only
for its own edge's far end to have a path: the tree grows a level a round. The distributed Prim
round reaches the same tree an edge a round: at N = 50 it waited out its order timeout (1 s)
with every follower hearing all 49 others. Positions first heard in flight differ from agent to
agent, and two trees of different snapshots can make a loop: exchanged positions only.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from mission.agent.model import AgentParams
from mission.agent.neighbours import NEAREST
from mission.guidance.graph import NO_NEIGHBOUR, hops_to_leader, nearest_connected_graph


def snapshot_tree_edge(p: AgentParams, seeded: Mapping[int, tuple[float, float]]) -> tuple[int | None, int]:
    """Aircraft ``p.id``'s out-neighbour in the planner's nearest-connected tree of the snapshot
    ``seeded`` (id -> ENU (x, y) m), if it holds every aircraft of the scenario (None otherwise,
    or if the tree has no edge for us), and our depth in it (hops to a leader; 0 without a
    tree). ~8 ms at N = 50: a missed tick in flight, so computed before arming."""
    ids = sorted(p.order, key=p.order.__getitem__)
    if p.graph == NEAREST or p.is_leader or not p.leaders or any(i not in seeded for i in ids):
        return None, 0
    index = {i: k for k, i in enumerate(ids)}
    if any(j not in index for j in p.fixed_edges.values()):
        return None, 0
    xy = [seeded[i] for i in ids]
    sense = np.array([[p.sense(a, xy[ka], b, xy[kb]) for kb, b in enumerate(ids)] for ka, a in enumerate(ids)])
    np.fill_diagonal(sense, False)
    leader = np.array([i in p.leaders for i in ids])
    fixed = np.array([index[p.fixed_edges[i]] if i in p.fixed_edges else NO_NEIGHBOUR for i in ids])
    tree = nearest_connected_graph(np.array(xy), leader, sense, fixed)
    me = index[p.id]
    if tree[me] == NO_NEIGHBOUR:
        return None, 0
    return ids[int(tree[me])], max(0, int(hops_to_leader(tree, leader)[0][me]))
