"""Distributed neighbour choice == the planner's graph (Prim-style nearest-connected, nearest)."""

import math
from dataclasses import replace

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mission.agent.core import AgentCore
from mission.agent.neighbours import Peer, choose_nearest_connected
from mission.guidance.graph import hops_to_leader, nearest_connected_graph, nearest_graph, sensing_matrix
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
        leader_ids = frozenset(ids[k] for k in leaders)
        cores[i] = AgentCore(
            agent_params(id=i, role=role, order=order, graph=graph, sense=sense, leaders=leader_ids, **extra)
        )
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


def _seeded_cores(pos, leaders, can_sense, fixed_edges=None, seed=None):
    cores, positions = _cores(pos, leaders, can_sense, "nearest-connected")
    if fixed_edges:
        cores = {
            i: AgentCore(replace(c.p, fixed_edges=fixed_edges, fixed_out=fixed_edges.get(i))) for i, c in cores.items()
        }
    for core in cores.values():
        core.seed_formation(positions if seed is None else seed)
    return cores, positions


def _scene_arrays(scene):
    """A drawn scene as (positions, leader indices, leader mask, sensing matrix)."""
    pts, n_leaders, reach = scene
    pos = np.array(pts)
    leaders = set(range(n_leaders))
    return pos, leaders, np.array([k in leaders for k in range(len(pos))]), sensing_matrix(pos, reach)


@settings(max_examples=60, deadline=None)
@given(scenes, st.booleans())
def test_with_the_whole_snapshot_the_planners_tree_grows_a_level_a_round(scene, fix_one):
    # Arrange: every agent seeded with every start position (exchanged before arming); maybe the
    # last aircraft, a follower, has its out-neighbour fixed to the first leader in the mission file
    pos, leaders, is_leader, can_sense = _scene_arrays(scene)
    n = len(pos)
    fixed = np.full(n, -1)
    fixed_edges = {}
    if fix_one and n - 1 not in leaders:
        fixed[n - 1], fixed_edges = 0, {n: 1}
    expected = nearest_connected_graph(pos, is_leader, can_sense, fixed)
    depth = hops_to_leader(expected, is_leader)[0]
    cores, positions = _seeded_cores(pos, leaders, can_sense, fixed_edges)
    # Act: one round at a time (round 0 hears nobody yet), noting when each follower commits
    committed, states, events = {}, None, {}
    for r in range(n + 2):
        commands, states = run_rounds(cores, positions, rounds=1, start_round=r, states=states)
        for i, cmd in commands.items():
            events.setdefault(i, []).extend(cmd.events)
            if cmd.out_neighbour is not None:
                committed.setdefault(i, r)
    # Assert: the planner's graph, each follower of it in the round of its depth in the tree
    got = [-1 if commands[i].out_neighbour is None else commands[i].out_neighbour - 1 for i in cores]
    assert got == expected.tolist()
    for i in cores:
        if expected[i - 1] != -1 and i not in fixed_edges:
            assert committed[i] == depth[i - 1], (i, committed[i], depth[i - 1])  # round d for depth d
            assert any("nearest-connected tree of the formation snapshot" in e for e in events[i])


def test_a_snapshot_without_every_aircraft_leaves_the_choice_to_the_rounds():
    # Leader 1 at 0; 3 is 8 m from it, 2 is 10 m from it and 5 m from 3: Prim joins 3 first, then 2 -> 3.
    pos = np.array([(0.0, 0.0), (10.0, 0.0), (6.4, 4.8)])
    can_sense = sensing_matrix(pos, 100.0)
    partial = {1: (0.0, 0.0), 2: (10.0, 0.0)}  # 3's start position was never exchanged
    cores, positions = _seeded_cores(pos, {0}, can_sense, seed=partial)
    commands, _ = run_rounds(cores, positions, rounds=2)
    assert commands[2].out_neighbour is None  # waits for 3's shorter edge, as the rounds do
    assert not any("tree of the formation snapshot" in e for c in commands.values() for e in c.events)
    commands, _ = run_rounds(cores, positions, rounds=10, start_round=2)
    assert [commands[i].out_neighbour for i in (2, 3)] == [3, 1]  # and the rounds reach the tree


def _narrow(core):
    """What the runner listens to: the out-neighbour, else the tree edge waited on, else everyone."""
    one = core.out_neighbour if core.out_neighbour is not None else core.waiting_on
    return None if one is None else {one}


@settings(max_examples=40, deadline=None)
@given(scenes)
def test_waiting_on_the_tree_edge_alone_gives_the_same_tree_as_fast(scene):
    # Arrange: seeded cores; after round 1 (whose states, everyone's, stand for the exchange's,
    # which the first tick takes in) each follower hears only the one aircraft it waits on
    pos, leaders, is_leader, can_sense = _scene_arrays(scene)
    n = len(pos)
    expected = nearest_connected_graph(pos, is_leader, can_sense, np.full(n, -1))
    depth = hops_to_leader(expected, is_leader)[0]
    cores, positions = _seeded_cores(pos, leaders, can_sense)
    # Act
    committed, states = {}, None
    for r in range(n + 2):
        hears = _narrow if r > 1 else None
        commands, states = run_rounds(cores, positions, rounds=1, start_round=r, states=states, hears=hears)
        for i, cmd in commands.items():
            if cmd.out_neighbour is not None:
                committed.setdefault(i, r)
    # Assert: the planner's graph, in the same rounds as hearing everyone; the wait is over
    got = [-1 if commands[i].out_neighbour is None else commands[i].out_neighbour - 1 for i in cores]
    assert got == expected.tolist()
    for i, core in cores.items():
        assert core.waiting_on is None
        if expected[i - 1] != -1:
            assert core.tree_edge == expected[i - 1] + 1
            assert committed[i] == depth[i - 1]


def test_a_silent_tree_edge_is_waited_on_longer_the_deeper_it_is_then_everyone_counts():
    # Leader 1, followers 2 (5 m from 3) and 3 (8 m from 1): the tree is 2 -> 3 -> 1, 2 two deep
    pos = np.array([(0.0, 0.0), (10.0, 0.0), (6.4, 4.8)])
    cores, positions = _seeded_cores(pos, {0}, sensing_matrix(pos, 100.0))
    assert (cores[2].tree_edge, cores[3].tree_edge) == (3, 1)
    assert cores[2].waiting_on == 3
    # 3 is heard in the exchange (rounds 0-1), then never again: 2 waits on it for the order
    # timeout plus a tree level's allowance per level of its depth (1 + 2 x 0.25 s = 30 rounds)
    p = cores[2].p
    patience_rounds = round((p.order_timeout_s + 2 * p.tree_level_s) / 0.05)
    _, states = run_rounds(cores, positions, rounds=2)
    commands, states = run_rounds(cores, positions, rounds=patience_rounds - 2, drop={3}, start_round=2, states=states)
    assert commands[2].out_neighbour is None and cores[2].waiting_on == 3  # past the order timeout, still waiting
    run_rounds(cores, positions, rounds=5, drop={3}, start_round=patience_rounds, states=states)
    assert cores[2].waiting_on is None and cores[2].out_neighbour == 1  # Prim's choice among those heard
