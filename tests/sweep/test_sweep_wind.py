"""`mission sweep --wind SPEED[:DIRECTIONS]`: every scene in the wind, from its own direction."""

import pytest

from mission.cli.sweep import _wind
from mission.errors import MissionError
from mission.scenario import load_scenario
from mission.sweep import SweepSettings, perturbed_scenes, run_sweep
from tests.conftest import CONFIG


def test_scenes_fly_in_the_wind_from_n_directions():
    sc = load_scenario(CONFIG / "case1.toml")
    flyable, _ = perturbed_scenes(sc, 4, 0, 5.0, 0.3, wind=(3.0, 4))
    dirs = [plan.scenario.wind.from_deg for _, plan in flyable]
    assert dirs == [0.0, 90.0, 180.0, 270.0][: len(dirs)]
    assert all(plan.scenario.wind.speed_mps == 3.0 for _, plan in flyable)


def test_a_wind_sweep_runs_and_says_so():
    sc = load_scenario(CONFIG / "case1.toml")
    settings = SweepSettings(c1=(1.0,), c2=(0.5, 1.0), n_scenes=2, duration_s=60.0, dt_s=0.01, spread_m=2.0,
                             heading_spread_rad=0.2, wind=(3.0, 2))  # fmt: skip
    result = run_sweep(sc, settings)
    assert result["wind"] == {"speed": 3.0, "directions": 2}
    assert result["scenes"]["flown"] == 2


@pytest.mark.parametrize("text", ["fast", "5:x", "-1", "5:0"])
def test_bad_wind_option_is_refused_in_one_line(text):
    with pytest.raises(MissionError, match="--wind"):
        _wind(text)
    assert _wind("6.5") == (6.5, 8) and _wind("6.5:3") == (6.5, 3)
