import numpy as np
import pytest

from mission.guidance.graph import (
    hops_to_leader,
    nearest_connected_graph,
    nearest_graph,
    sensing_matrix,
)
from mission.guidance.stability import edge_stability


def test_nearest_rule_makes_a_follower_2_cycle_and_connected_rule_fixes_it():
    # Followers 1 and 2 are each other's nearest; the leader 0 is far away.
    pos = np.array([[0.0, 0.0], [100.0, 0.0], [105.0, 0.0]])
    lead = np.array([True, False, False])
    sense = sensing_matrix(pos, np.inf)
    out = nearest_graph(pos, lead, sense)
    assert list(out) == [-1, 2, 1]
    assert list(hops_to_leader(out, lead)[0]) == [0, -1, -1]
    fixed = nearest_connected_graph(pos, lead, sense)
    hops, root = hops_to_leader(fixed, lead)
    assert list(fixed) == [-1, 0, 1] and list(hops) == [0, 1, 2] and list(root) == [0, 0, 0]


def test_explicit_sensing_lists_and_range():
    pos = np.array([[0.0, 0.0], [10.0, 0.0], [500.0, 0.0]])
    sense = sensing_matrix(pos, 100.0, [None, [2], None])
    assert sense[0, 1] and not sense[0, 2]
    assert sense[1, 2] and not sense[1, 0]
    assert not sense.diagonal().any()


def test_random_scenes_connected_rule_always_satisfies_assumption1():
    rng = np.random.default_rng(7)
    broken = 0
    for _ in range(200):
        pos = rng.uniform(0, 100, (5, 2))
        lead = np.array([True, False, False, False, False])
        sense = sensing_matrix(pos, np.inf)
        broken += (hops_to_leader(nearest_graph(pos, lead, sense), lead)[0] < 0).any()
        assert (hops_to_leader(nearest_connected_graph(pos, lead, sense), lead)[0] >= 0).all()
    # docs/guides/paper-findings.md: the raw rule breaks Assumption 1 in most such scenes.
    assert broken > 100


@pytest.mark.parametrize("omega", [1.4, -1.4])
def test_edge_stability_matches_spec_findings(omega):
    # C2/|omega| <= 0.7 with C1/|omega| >= 0.35: stable across k.
    for k in (0.1, 0.5, 1.0, 2.0, 5.0, 10.0):
        st = edge_stability(20.0 * k, 20.0, omega, 0.5 * abs(omega), 0.7 * abs(omega))
        assert st["max_real"] < 0, (k, st)
    # C2/|omega| ~ 1.43 (the paper's gains in Case 1): unstable for a faster follower.
    assert edge_stability(35.0, 18.0, omega, 1.0, 2.0)["max_real"] > 0
    assert edge_stability(18.0, 28.0, omega, 1.0, 2.0)["max_real"] < 0


def test_edge_stability_depends_only_on_ratios():
    a = edge_stability(30.0, 20.0, 1.0, 0.6, 0.5)["max_real"]
    b = edge_stability(60.0, 40.0, 2.0, 1.2, 1.0)["max_real"]  # everything x2 in rate
    assert np.isclose(2 * a, b, rtol=1e-4)
