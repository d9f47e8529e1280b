"""docs/reference/scenario.md#safety ``[safety]``: optional, typed, and every refusal names the file and the key."""

import pytest

from mission.cli.swarm import builtin_scenario_path
from mission.errors import ScenarioError
from mission.scenario import SafetySettings, load_scenario
from tests.conftest import CONFIG
from tests.scenario.test_loader import BASE, load, refuse

FULL = """
[safety]
fence_radius = 1500.0
fence_alt_min = 30.0
fence_alt_max = 400
fence_action = "rtl"
fs_long_timeout = 20.0
fs_long_action = "glide"
min_vertical_separation = 20.0
"""


def test_absent_table_means_nothing_set():
    s = load(BASE).safety
    assert s == SafetySettings()
    assert all(getattr(s, k) is None for k in SafetySettings.__dataclass_fields__)
    assert not s.has_fence


def test_every_key_is_read_with_its_name():
    s = load(BASE + FULL).safety
    assert (s.fence_radius, s.fence_alt_min, s.fence_alt_max) == (1500.0, 30.0, 400.0)
    assert isinstance(s.fence_alt_max, float)  # an integer in the file still comes out a float
    assert (s.fence_action, s.fs_long_action) == ("rtl", "glide")
    assert (s.fs_long_timeout, s.min_vertical_separation) == (20.0, 20.0)
    assert s.has_fence


def test_keys_are_independent():
    s = load(BASE + "[safety]\nfence_alt_max = 200.0\n").safety
    assert s.fence_alt_max == 200.0 and s.fence_radius is None and s.fence_action is None
    assert s.has_fence


@pytest.mark.parametrize(
    "line, fragments",
    [
        ("fence_radius = -5.0", ("[safety]", "'fence_radius'", "[30, 10000] m")),
        ("fence_radius = 0.0", ("'fence_radius'",)),
        ("fence_alt_max = 5.0", ("'fence_alt_max'", "[10, 1000]")),
        ("fence_alt_min = -500.0", ("'fence_alt_min'",)),
        ("fs_long_timeout = 0.0", ("'fs_long_timeout'", "s, got 0.0")),
        ("min_vertical_separation = -1.0", ("'min_vertical_separation'",)),
        ("fence_alt_min = 100.0\nfence_alt_max = 100.0", ("'fence_alt_min'", "'fence_alt_max'", "min < max")),
        ('fence_action = "land"', ("[safety]", "'fence_action'")),
        ('fs_long_action = "rtl-ish"', ("'fs_long_action'",)),
        ('fence_radius = "big"', ("'fence_radius'", "str")),
        ("fence_radius = true", ("'fence_radius'", "bool")),
        ("fence = 1", ("[safety]", "unknown key 'fence'", "fence_radius")),
        ("fence_radius = inf", ("fence_radius", "non-finite")),
        ("fs_long_timeout = nan", ("fs_long_timeout", "non-finite")),
    ],
)
def test_refusals_name_the_key(line, fragments):
    refuse(BASE + f"[safety]\n{line}\n", *fragments)


def test_safety_must_be_a_table():
    refuse("safety = 3\n" + BASE, "[safety]", "table")


def test_shipped_scenarios_carry_a_sane_safety_table():
    for path in [builtin_scenario_path(), *CONFIG.glob("jsbsim_*.toml")]:
        s = load_scenario(path)
        assert s.safety.has_fence, path
        assert s.safety.fence_alt_min < min(v.altitude_m for v in s.vehicles), path
        assert s.safety.fence_alt_max > max(v.altitude_m for v in s.vehicles), path


def test_errors_are_scenario_errors():
    with pytest.raises(ScenarioError):
        load(BASE + "[safety]\nfence_radius = 1.0\n")
