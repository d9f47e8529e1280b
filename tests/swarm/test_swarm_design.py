"""`mission swarm`'s planning step (mission.swarm.design): designed gains when the scenario gives none."""

import dataclasses
import math
from pathlib import Path

import pytest

from mission.errors import MissionError
from mission.plan import build_plan
from mission.plan.certificate import plan_certificates
from mission.scenario import load_scenario
from mission.swarm.design import design_for_swarm, design_lines, wants_design, write_designed_scenario

BUILTIN = Path("mission/scenario/builtin.toml")


@pytest.fixture(scope="module")
def designed():
    plan = build_plan(load_scenario(BUILTIN))
    return plan, design_for_swarm(plan, "mock", 600.0, 0.01)


def test_only_a_scenario_without_any_gains_is_designed():
    sc = load_scenario(BUILTIN)
    assert wants_design(build_plan(sc))
    pair = dataclasses.replace(sc, guidance=dataclasses.replace(sc.guidance, c1=0.035, c2=0.15))
    assert not wants_design(build_plan(pair))
    v2 = dataclasses.replace(sc.vehicle(2), gains=(0.05, 0.1))
    own = dataclasses.replace(sc, vehicles=tuple(v2 if v.id == 2 else v for v in sc.vehicles))
    assert not wants_design(build_plan(own))


def test_every_follower_gets_certified_gains_and_is_flown_in(designed):
    plan, sd = designed
    followers = {v.id for v in plan.vehicles if v.role == "follower"}
    assert set(sd.design.edges) == followers and not sd.design.undesigned
    for c in plan_certificates(sd.design.plan, "mock"):
        assert c.certified, c.follower
    assert all(sd.flown_s[vid] is not None for vid in followers)
    lines = design_lines(sd, "mock")
    assert len(lines) == 1 + len(followers)
    assert all(f"follower {vid} ->" in "".join(lines) for vid in followers)


def test_the_written_scenario_plans_to_the_designed_gains(designed, tmp_path):
    _, sd = designed
    path, again = write_designed_scenario(BUILTIN, sd.design, tmp_path)
    assert path.exists() and path.parent == tmp_path
    reloaded = build_plan(load_scenario(path))  # what each agent builds from the file
    for vid in sd.design.edges:
        got, want = reloaded.gains_of(vid), sd.design.plan.gains_of(vid)
        assert all(math.isclose(a, b, rel_tol=1e-6) for a, b in zip(got, want)), vid
        assert reloaded.vehicle(vid).out_neighbour == sd.design.plan.vehicle(vid).out_neighbour
    assert again.vehicle_gains == reloaded.vehicle_gains


def test_a_design_the_file_cannot_carry_is_refused(designed, tmp_path):
    _, sd = designed
    plan = sd.design.plan
    wrong = tuple((vid, a, b, src) for vid, a, b, src in plan.vehicle_gains)
    other = dataclasses.replace(load_scenario(BUILTIN), name="builtin")
    # a design whose graph differs from what the file plans to (nearest-connected moves 4 to 5)
    nearest = dataclasses.replace(other, guidance=dataclasses.replace(other.guidance, graph="nearest-connected"))
    bad = dataclasses.replace(sd.design, plan=dataclasses.replace(build_plan(nearest), vehicle_gains=wrong))
    with pytest.raises(MissionError, match="does not plan to them"):
        write_designed_scenario(BUILTIN, bad, tmp_path)
    assert not list(tmp_path.iterdir())
