"""The wind keys (docs/guides/wind.md): [wind], [guidance] wind_mode, per-vehicle airspeed_range."""

import math

import pytest

from mission.errors import ScenarioError
from mission.scenario import scenario_from_toml
from tests.scenario.test_loader import BASE, load, refuse


def test_no_wind_table_means_still_air_and_ground_mode():
    sc = load(BASE)
    assert sc.wind is None
    assert sc.guidance.wind_mode == "ground"
    assert sc.vehicle(2).airspeed_bounds == pytest.approx((0.7 * 35.0, 1.3 * 35.0))


def test_wind_table_as_written():
    sc = load(
        BASE
        + '[wind]\nspeed = 6.5\nfrom_deg = 250.0\nturbulence = "moderate"\nseed = 7\n'
        + '[guidance]\nwind_mode = "air"\n'
    )
    w = sc.wind
    assert (w.speed_mps, w.from_deg, w.design_speed_mps, w.turbulence, w.seed) == (6.5, 250.0, 6.5, "moderate", 7)
    assert sc.guidance.wind_mode == "air"
    # From 250 deg (WSW) the air moves towards 070: east and a little north.
    wx, wy = w.velocity_enu
    assert math.hypot(wx, wy) == pytest.approx(6.5)
    assert math.degrees(math.atan2(wx, wy)) % 360 == pytest.approx(70.0)


def test_airspeed_range_per_vehicle_and_from_defaults():
    text = BASE.replace("[defaults]\n", "[defaults]\nairspeed_range = [20.0, 40.0]\n")
    text = text.replace("speed = 28.0\n", "speed = 28.0\nairspeed_range = [18.0, 36.0]\n")
    sc = load(text)
    assert sc.vehicle(1).airspeed_bounds == (18.0, 36.0)
    assert sc.vehicle(2).airspeed_bounds == (20.0, 40.0)


@pytest.mark.parametrize(
    "extra, fragments",
    [
        ("[wind]\nfrom_deg = 10.0\n", ("[wind]", "missing key 'speed'")),
        ("[wind]\nspeed = -1.0\n", ("[wind] key 'speed'", "[0, 100]")),
        ("[wind]\nspeed = 5.0\ndesign_speed = 4.0\n", ("[wind] key 'design_speed'", ">= speed")),
        ("[wind]\nspeed = 5.0\nturbulence = 'wild'\n", ("[wind] key 'turbulence'",)),
        ("[wind]\nspeed = 5.0\ngusts = 1\n", ("[wind]", "unknown key 'gusts'")),
        ("[wind]\nspeed = 5.0\nseed = -3\n", ("[wind] key 'seed'",)),
        ("[guidance]\nwind_mode = 'sideways'\n", ("[guidance] key 'wind_mode'",)),
    ],
)
def test_bad_wind_keys_are_refused_naming_the_key(extra, fragments):
    refuse(BASE + extra, "bad.toml", *fragments)


def test_bad_airspeed_range_names_the_vehicle():
    text = BASE.replace("speed = 35.0\n", "speed = 35.0\nairspeed_range = [36.0, 50.0]\n")
    with pytest.raises(ScenarioError) as info:
        scenario_from_toml(text, source="bad.toml")
    assert "bad.toml: vehicle 2: key 'airspeed_range'" in str(info.value)
