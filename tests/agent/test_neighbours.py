"""Distributed neighbour choice == the planner's graph (Prim-style nearest-connected, nearest)."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mission.agent.core import AgentCore
from mission.agent.neighbours import Peer, choose_nearest_connected
from mission.guidance.graph import nearest_connected_graph, nearest_graph, sensing_matrix
from tests.agent.params import agent_params
from tests.agent.rounds import run_rounds


def _cores(pos, leaders, sense_matrix, graph):
    n = len(pos)
    ids = list(range(1, n + 1))
    order = {i: k for k, i in enumerate(ids)}

    def sense(i, _pi, j, _pj):
        return bool(sense_matrix[order[i], order[j]])

    cores = {}
    for k, i in enumerate(ids):
        role = "leader" if k in leaders else "follower"
        extra = dict(target_m=(0.0, 0.0), orbit_radius_m=50.0, orbit_direction=1) if role == "leader" else {}
        cores[i] = AgentCore(agent_params(id=i, role=role, order=order, graph=graph, sense=sense, **extra))
    return cores, {i: tuple(pos[k]) for k, i in enumerate(ids)}


def _distributed(pos, leaders, sense_matrix, graph):
    cores, positions = _cores(pos, leaders, sense_matrix, graph)
    commands, _ = run_rounds(cores, positions, rounds=3 * len(pos) + 5)
    return np.array([-1 if commands[i].out_neighbour is None else commands[i].out_neighbour - 1 for i in cores])


scenes = st.integers(3, 9).flatmap(
    lambda n: st.tuples(
        st.lists(st.tuples(st.floats(-100, 100), st.floats(-100, 100)), min_size=n, max_size=n),
        st.integers(1, 2),
        st.floats(30.0, 300.0),
    )
)


@settings(max_examples=60, deadline=None)
@given(scenes)
def test_distributed_nearest_connected_equals_the_planner(scene):
    # Arrange
    pts, n_leaders, reach = scene
    pos = np.array(pts)
    leaders = set(range(n_leaders))
    is_leader = np.array([k in leaders for k in range(len(pos))])
    can_sense = sensing_matrix(pos, reach)
    # Act
    expected = nearest_connected_graph(pos, is_leader, can_sense)
    got = _distributed(pos, leaders, can_sense, "nearest-connected")
    # Assert
    assert got.tolist() == expected.tolist()


@settings(max_examples=30, deadline=None)
@given(scenes)
def test_distributed_nearest_equals_the_paper_rule(scene):
    pts, n_leaders, reach = scene
    pos = np.array(pts)
    leaders = set(range(n_leaders))
    is_leader = np.array([k in leaders for k in range(len(pos))])
    can_sense = sensing_matrix(pos, reach)
    assert (
        _distributed(pos, leaders, can_sense, "nearest").tolist() == nearest_graph(pos, is_leader, can_sense).tolist()
    )


def test_a_follower_waits_for_a_shorter_edge_elsewhere():
    # Leader L at 0; B is 8 m from L, A is 10 m from L and 5 m from B: Prim joins B first, then A -> B.
    order = {1: 0, 2: 1, 3: 2}
    always = lambda i, pi, j, pj: True  # noqa: E731
    me = Peer(2, "follower", 10.0, 0.0, None, None)
    peers = {1: Peer(1, "leader", 0.0, 0.0, 0, None), 3: Peer(3, "follower", 6.4, 4.8, None, None)}
    choice = choose_nearest_connected(me, peers, always, order)
    assert choice.neighbour is None and "follower 3" in choice.why
    assert choose_nearest_connected(me, peers, always, order, wait_for_order=False).neighbour == 1
    peers[3] = Peer(3, "follower", 6.4, 4.8, 1, 1)
    assert choose_nearest_connected(me, peers, always, order).neighbour == 3
    assert math.isclose(choose_nearest_connected(me, peers, always, order).distance_m, math.hypot(3.6, 4.8))
