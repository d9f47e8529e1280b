"""Per-follower gains: ``gains = [C1, C2]`` per [[vehicle]] (docs/reference/scenario.md)."""

import dataclasses

import numpy as np
import pytest

from mission.agent.core import params_from_plan
from mission.errors import ScenarioError
from mission.plan import build_plan
from mission.scenario import load_scenario
from mission.scenario.loader import scenario_from_toml
from mission.sim.numba_engine import integrate_numba
from mission.sim.numpy_engine import integrate_numpy
from mission.sim.problem import problem_from_plans
from mission.sim.run import simulate
from tests.conftest import CONFIG

BASE = """
schema = 1
[world]
target = [0.0, 0.0]
origin = { lat = 47.0, lon = 8.0 }
[guidance]
c1 = 0.05
c2 = 0.15
[defaults]
bank_limits_deg = [30.0, 30.0]
%s
[[vehicle]]
id = 1
role = "leader"
position = [250.0, -150.0]
course_deg = 20.0
speed = 30.0
orbit_radius = 300.0
%s
[[vehicle]]
id = 2
role = "follower"
position = [420.0, 80.0]
course_deg = 300.0
speed = 35.0
%s
[[vehicle]]
id = 3
role = "follower"
position = [-120.0, -380.0]
course_deg = 75.0
speed = 25.0
"""


def _load(defaults="", leader="", follower=""):
    return scenario_from_toml(BASE % (defaults, leader, follower), source="t.toml")


def test_follower_gains_reach_plan_engines_agent_and_summary():
    plan = build_plan(_load(follower="gains = [0.4, 0.3]"))
    assert plan.gains_of(2) == (0.4, 0.3)
    assert plan.gains_of(3) == (0.05, 0.15)  # the [guidance] pair stays the default
    p = problem_from_plans([plan])
    assert list(p.c1[1:]) == [0.4, 0.05] and list(p.c2[1:]) == [0.3, 0.15]
    assert (params_from_plan(plan, 2).c1, params_from_plan(plan, 2).c2) == (0.4, 0.3)
    assert params_from_plan(plan, 3).c1 == 0.05
    summary, _ = simulate(plan, 5.0, 0.01)
    assert summary["gains"]["per_vehicle"] == {"2": {"c1": 0.4, "c2": 0.3, "source": "scenario"}}


def test_defaults_gains_apply_to_followers_only():
    plan = build_plan(_load(defaults="gains = [0.2, 0.1]"))
    assert plan.gains_of(2) == plan.gains_of(3) == (0.2, 0.1)
    assert [vid for vid, *_ in plan.vehicle_gains] == [2, 3]


@pytest.mark.parametrize(
    ("leader", "follower", "needle"),
    [
        ("gains = [0.1, 0.1]", "", "vehicle 1: key 'gains': only followers"),
        ("", "gains = [0.0, 0.1]", "vehicle 2: key 'gains': need [C1, C2] with C1 > 0"),
        ("", "gains = [0.1, -1.0]", "vehicle 2: key 'gains': need [C1, C2] with C1 > 0 and C2 >= 0"),
    ],
)
def test_bad_gains_are_refused_naming_file_vehicle_and_key(leader, follower, needle):
    with pytest.raises(ScenarioError) as err:
        _load(leader=leader, follower=follower)
    assert "t.toml" in str(err.value) and needle in str(err.value)


def test_bad_gains_are_reported_with_the_other_errors():
    with pytest.raises(ScenarioError) as err:
        _load(leader="gains = [0.1, 0.1]", follower="gains = [-1.0, 0.1]\nspeed_x = 1")
    text = str(err.value)
    assert "vehicle 1: key 'gains'" in text and "vehicle 2" in text


def test_a_scenario_without_vehicle_gains_flies_as_before():
    """The per-vehicle columns equal the uniform pair, and giving every follower the uniform pair
    as its own flies bit for bit the same in both engines."""
    plan = build_plan(load_scenario(CONFIG / "case1.toml"))
    assert plan.vehicle_gains == ()
    own = tuple((v.id, plan.c1, plan.c2, "scenario") for v in plan.vehicles if v.role == "follower")
    same = dataclasses.replace(plan, vehicle_gains=own)
    for integrate in (integrate_numpy, integrate_numba):
        a = integrate(problem_from_plans([plan]), 5.0, 0.01, trace_every=50)
        b = integrate(problem_from_plans([same]), 5.0, 0.01, trace_every=50)
        assert np.array_equal(a.x, b.x) and np.array_equal(a.trace_u, b.trace_u)


def test_engines_agree_with_per_vehicle_gains():
    plan = build_plan(_load(follower="gains = [0.4, 0.3]"))
    p = problem_from_plans([plan])
    a = integrate_numba(p, 10.0, 0.01, trace_every=50)
    b = integrate_numpy(p, 10.0, 0.01, trace_every=50)
    np.testing.assert_allclose(a.trace_x, b.trace_x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.trace_u, b.trace_u, rtol=0, atol=1e-9)


def test_agents_fly_the_fastest_certified_tree_as_fixed_edges():
    sc = load_scenario("mission/scenario/builtin.toml")
    sc = dataclasses.replace(sc, guidance=dataclasses.replace(sc.guidance, graph="fastest-certified"))
    plan = build_plan(sc)
    p4 = params_from_plan(plan, 4)
    assert p4.graph == "nearest-connected"  # the agents' rule; the tree itself is fixed
    assert p4.fixed_out == plan.vehicle(4).out_neighbour
    assert p4.fixed_edges == {v.id: v.out_neighbour for v in plan.vehicles if v.out_neighbour is not None}
