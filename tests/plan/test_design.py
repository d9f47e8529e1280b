"""The gain and neighbour designer (mission.plan.design) on the built-in scenario."""

import dataclasses

import pytest

from mission.plan import build_plan
from mission.plan.certificate import plan_certificates
from mission.plan.design import design_plan
from mission.scenario import load_scenario

BUILTIN = "mission/scenario/builtin.toml"


@pytest.fixture(scope="module")
def builtin():
    return load_scenario(BUILTIN)


@pytest.mark.parametrize("airframe", ["mock", "jsbsim"])
def test_designed_gains_are_certified_and_no_edge_is_slower_than_under_the_uniform_pair(builtin, airframe):
    plan = build_plan(builtin)
    uniform = {c.follower: c for c in plan_certificates(plan, airframe)}
    d = design_plan(plan, airframe)
    assert not d.undesigned
    designed = {c.follower: c for c in plan_certificates(d.plan, airframe)}
    for vid, c in designed.items():
        assert c.certified
        assert (c.c1, c.c2) == d.plan.gains_of(vid) == (d.edges[vid].c1, d.edges[vid].c2)
        assert c.decay >= uniform[vid].decay * 0.999
    assert min(c.decay for c in designed.values()) > min(c.decay for c in uniform.values())


def test_fastest_certified_graph_keeps_assumption1_and_raises_the_slowest_edge(builtin):
    # the built-in names "fastest-certified"; the plain rule is the one it had before
    nearest = dataclasses.replace(builtin, guidance=dataclasses.replace(builtin.guidance, graph="nearest-connected"))
    fast = dataclasses.replace(builtin, guidance=dataclasses.replace(builtin.guidance, graph="fastest-certified"))
    plain, tree = design_plan(build_plan(nearest), "mock"), design_plan(build_plan(fast), "mock")
    assert {v.id: v.out_neighbour for v in tree.plan.vehicles} != {v.id: v.out_neighbour for v in plain.plan.vehicles}
    assert tree.plan.no_path == ()
    assert all(v.root_leader == 1 for v in tree.plan.vehicles)
    slowest = min(e.certificate.decay for e in tree.edges.values())
    assert slowest >= min(e.certificate.decay for e in plain.edges.values())
    assert slowest >= 0.04  # issue 26's target: twice the uniform pair's 0.020 1/s


def test_scenario_gains_are_kept_by_the_designer(builtin):
    v2 = dataclasses.replace(builtin.vehicle(2), gains=(0.05, 0.1))
    sc = dataclasses.replace(builtin, vehicles=tuple(v2 if v.id == 2 else v for v in builtin.vehicles))
    d = design_plan(build_plan(sc), "mock")
    assert d.plan.gains_of(2) == (0.05, 0.1) and d.plan.gains_source_of(2) == "scenario"
    assert d.plan.gains_source_of(3) == "designed"
