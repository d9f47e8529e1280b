"""Grid specs and perturbed scenes: pure, seeded, bounded."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mission.errors import MissionError
from mission.scenario import load_scenario
from mission.sweep import SweepError, parse_grid, perturbed_scenes
from mission.sweep.scenes import perturb, scene_rng
from tests.conftest import CONFIG


@given(
    st.floats(0.01, 10.0),
    st.floats(0.0, 10.0),
    st.integers(2, 50),
)
def test_grid_spec_gives_n_points_from_a_to_b(a, width, n):
    b = a + width + 1e-3
    values = parse_grid(f"{a!r}:{b!r}:{n}", "--c1")
    assert values.shape == (n,)
    assert values[0] == pytest.approx(a) and values[-1] == pytest.approx(b)
    assert np.all(np.diff(values) > 0)


def test_single_point_grid():
    assert parse_grid("1:1:1", "--c2").tolist() == [1.0]


@pytest.mark.parametrize(
    "spec, words",
    [
        ("1:2", "expected A:B:N"),
        ("1:2:3:4", "expected A:B:N"),
        ("a:2:3", "must be numbers"),
        ("1:2:x", "whole number"),
        ("1:2:2.5", "whole number"),
        ("0:2:3", "> 0"),
        ("-1:2:3", "> 0"),
        ("2:1:3", "B must be >= A"),
        ("1:2:0", "between 1 and"),
        ("1:2:1", "N = 1 needs A == B"),
        ("1:1:3", "N > 1 needs B > A"),
        ("nan:2:3", "finite"),
        ("1:inf:3", "finite"),
    ],
)
def test_bad_grid_spec_is_one_clear_error(spec, words):
    with pytest.raises(SweepError, match=words) as info:
        parse_grid(spec, "--c1")
    assert isinstance(info.value, MissionError)
    assert str(info.value).startswith(f"--c1 {spec!r}") and "\n" not in str(info.value)


def test_scene_k_is_the_same_whatever_the_number_of_scenes():
    sc = load_scenario(CONFIG / "case1.toml")
    few, _ = perturbed_scenes(sc, 3, seed=7, spread_m=10.0, heading_spread_rad=math.pi)
    many, _ = perturbed_scenes(sc, 6, seed=7, spread_m=10.0, heading_spread_rad=math.pi)
    other, _ = perturbed_scenes(sc, 3, seed=8, spread_m=10.0, heading_spread_rad=math.pi)
    pos = [[v.position_m for v in p.scenario.vehicles] for _, p in few]
    assert pos == [[v.position_m for v in p.scenario.vehicles] for _, p in many[:3]]
    assert pos != [[v.position_m for v in p.scenario.vehicles] for _, p in other]


@given(st.integers(0, 10_000), st.floats(0.0, 50.0), st.floats(0.0, math.pi))
def test_perturbation_stays_inside_its_disc_and_heading_range(seed, spread, heading):
    sc = load_scenario(CONFIG / "case1.toml")
    moved = perturb(sc, scene_rng(seed, 0), spread, heading)
    for a, b in zip(sc.vehicles, moved.vehicles):
        assert math.dist(a.position_m, b.position_m) <= spread + 1e-9
        turn = (b.gamma_rad - a.gamma_rad + math.pi) % (2 * math.pi) - math.pi
        assert abs(turn) <= heading + 1e-9
        assert (a.id, a.speed_mps, a.turn_rate_limits) == (b.id, b.speed_mps, b.turn_rate_limits)


def test_zero_spread_is_the_scenario_itself():
    sc = load_scenario(CONFIG / "case1.toml")
    [(_, plan)], dropped = perturbed_scenes(sc, 1, seed=0, spread_m=0.0, heading_spread_rad=0.0)
    assert not dropped
    for a, b in zip(sc.vehicles, plan.scenario.vehicles):
        assert a.position_m == pytest.approx(b.position_m) and a.gamma_rad == pytest.approx(b.gamma_rad)


def test_scenes_that_no_gains_could_fix_are_dropped_with_a_reason():
    # case2 needs its restricted sensing lists; a 300 m spread tears the graph or the leaders'
    # CC paths apart in some scenes, and those are reported, not flown.
    sc = load_scenario(CONFIG / "case2.toml")
    flyable, dropped = perturbed_scenes(sc, 12, seed=1, spread_m=300.0, heading_spread_rad=math.pi)
    assert len(flyable) + len(dropped) == 12
    assert dropped, "expected some unflyable scenes at this spread"
    assert all(isinstance(why, str) and why for _, why in dropped)
