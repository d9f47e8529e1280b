"""Every refusal of the scenario loader (docs/reference/scenario.md): one line per problem naming
the file, the vehicle and the key, all problems of a file at once (up to ten)."""

import math

import pytest

from mission.errors import ScenarioError
from mission.scenario import load_scenario, scenario_from_toml
from tests.conftest import CONFIG

BASE = """
schema = 1
[world]
target = [0.0, 0.0]
origin = { lat = 47.0, lon = 8.0, alt = 400.0 }
[defaults]
turn_rate_limits = [-8.0, 4.0]
[[vehicle]]
id = 1
role = "leader"
position = [2.0, 1.0]
gamma = -2.53
speed = 28.0
orbit_radius = 20.0
[[vehicle]]
id = 2
role = "follower"
position = [34.0, -5.0]
gamma = -1.57
speed = 35.0
"""


def load(text):
    return scenario_from_toml(text, source="bad.toml")


def refuse(text, *fragments, lines=1):
    with pytest.raises(ScenarioError) as info:
        load(text)
    msg = str(info.value)
    assert all(line.startswith("bad.toml: ") for line in msg.splitlines()), msg
    for f in fragments:
        assert f in msg, (f, msg)
    assert len(msg.splitlines()) == lines, msg
    return msg


def test_base_loads_with_defaults():
    s = load(BASE)
    assert s.name == "scenario" and s.sim.duration_s == 120.0 and s.sim.dt_s == 0.01
    assert s.guidance.graph == "nearest-connected" and math.isinf(s.guidance.sensing_range_m)
    assert s.guidance.rate_hz == 20.0 and s.guidance.c1 is None
    assert s.vehicle(2).turn_rate_limits == (-8.0, 4.0) and s.vehicle(1).orbit_direction == "auto"
    assert s.vehicle(2).altitude_m == 100.0


def test_course_deg_and_bank_limits_are_converted():
    text = BASE.replace("gamma = -1.57", "course_deg = 90.0").replace(
        "speed = 35.0", "speed = 35.0\nbank_limits_deg = [35.0, 12.0]"
    )
    v = load(text).vehicle(2)
    assert v.gamma_rad == pytest.approx(0.0)
    assert v.turn_rate_limits[1] == pytest.approx(9.80665 * math.tan(math.radians(35)) / 35.0)
    assert v.turn_rate_limits[0] == pytest.approx(-9.80665 * math.tan(math.radians(12)) / 35.0)


def test_shipped_scenarios_load():
    for path in CONFIG.glob("*.toml"):
        assert load_scenario(path).vehicles


def test_unknown_key_in_vehicle():
    refuse(BASE.replace("speed = 35.0", "speed = 35.0\nsped = 3.0"), "vehicle 2", "'sped'")


def test_unknown_top_level_and_section_keys():
    refuse(BASE + "\nfoo = 1\n", "'foo'")
    refuse(BASE.replace("[world]", "[world]\nwind = 3"), "[world]", "'wind'")


def test_unknown_key_with_a_newline_is_refused_not_crashed():
    # A quoted TOML key may hold a newline; msgspec's message then spans two lines.
    refuse(BASE.replace("[world]", '[world]\n"tar\\nget" = 3'), "[world]", "unknown key 'tar\\nget'", "target")


def test_wrong_type():
    refuse(BASE.replace("speed = 35.0", 'speed = "fast"'), "vehicle 2", "'speed'", "str")


def test_duplicate_ids():
    refuse(BASE.replace("id = 2", "id = 1"), "vehicle 1", "'id'", "duplicate")


def test_follower_with_orbit_radius():
    refuse(BASE.replace("speed = 35.0", "speed = 35.0\norbit_radius = 10.0"), "vehicle 2", "'orbit_radius'")


def test_both_gamma_and_course():
    refuse(BASE.replace("gamma = -1.57", "gamma = -1.57\ncourse_deg = 10.0"), "vehicle 2", "'gamma'", "'course_deg'")


@pytest.mark.parametrize("limits", ["[0.0, 4.0]", "[1.0, 4.0]", "[-8.0, 0.0]", "[-8.0, -1.0]"])
def test_limit_signs(limits):
    refuse(
        BASE.replace("speed = 35.0", f"speed = 35.0\nturn_rate_limits = {limits}"), "vehicle 2", "'turn_rate_limits'"
    )


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_non_finite_numbers(value):
    # Named by the vehicle's id, like every other refusal; said once, not again by the "> 0" rule.
    msg = refuse(BASE.replace("speed = 35.0", f"speed = {value}"), "non-finite")
    assert msg == f"bad.toml: vehicle 2: key 'speed': non-finite number {float(value)}"
    refuse(BASE.replace("target = [0.0, 0.0]", f"target = [{value}, 0.0]"), "[world] key 'target'", "non-finite")
    # A vehicle without a usable id is named by its place in the file.
    refuse(BASE.replace("id = 2", "").replace("speed = 35.0", f"speed = {value}"), "[[vehicle]] #2", lines=2)


def test_missing_required_pieces():
    refuse(BASE.replace("schema = 1", ""), "'schema'")
    refuse(BASE.replace('role = "leader"', 'role = "follower"').replace("orbit_radius = 20.0", ""), "no leader")
    refuse(BASE.replace("speed = 35.0", ""), "vehicle 2", "'speed'")
    refuse(BASE.replace("gamma = -1.57", ""), "vehicle 2", "heading")
    both = refuse(BASE.replace("[defaults]\nturn_rate_limits = [-8.0, 4.0]", ""), "limits", lines=2)
    assert "vehicle 1: missing limits" in both and "vehicle 2: missing limits" in both


def test_other_refusals():
    refuse(BASE.replace("schema = 1", "schema = 2"), "'schema'")
    refuse(BASE.replace("id = 2", "id = 251"), "'id'")
    refuse(BASE.replace("speed = 35.0", "speed = 35.0\nsenses = [9]"), "vehicle 2", "'senses'")
    refuse(BASE.replace("speed = 35.0", "speed = 35.0\nout_neighbour = 2"), "vehicle 2", "'out_neighbour'")
    refuse(BASE.replace("orbit_radius = 20.0", ""), "vehicle 1", "orbit_radius", "[leaders]")
    refuse(BASE + '\n[guidance]\ngraph = "all"\n', "[guidance]", "'graph'")
    refuse(BASE + "\n[guidance]\nc1 = 1.0\n", "c1", "c2")
    refuse("schema = 1\n[world\n", "not valid TOML")


def test_missing_file_is_one_clear_error(tmp_path):
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario(tmp_path / "nope.toml")


def test_aircraft_defaults_to_c172x_and_follows_defaults_and_vehicle():
    assert load(BASE).vehicle(1).aircraft == "c172x"
    s = load(
        BASE.replace("[defaults]", '[defaults]\naircraft = "J3Cub"').replace(
            "speed = 35.0", 'speed = 35.0\naircraft = "c172p"'
        )
    )
    assert s.vehicle(1).aircraft == "J3Cub" and s.vehicle(2).aircraft == "c172p"
    refuse(BASE.replace("speed = 35.0", 'speed = 35.0\naircraft = "../etc"'), "vehicle 2", "'aircraft'")
    refuse(BASE.replace("speed = 35.0", "speed = 35.0\naircraft = 3"), "vehicle 2", "'aircraft'")


def test_enum_errors_list_the_allowed_values():
    msg = refuse(BASE + '\n[guidance]\ngraph = "all"\n', "[guidance] key 'graph'")
    assert "(allowed: 'nearest', 'nearest-connected', 'fastest-certified')" in msg
    msg = refuse(BASE.replace("orbit_radius = 20.0", 'orbit_radius = 20.0\norbit_direction = "left"'), "vehicle 1")
    assert "key 'orbit_direction'" in msg and "(allowed: 'ccw', 'cw', 'auto')" in msg
    msg = refuse(BASE + '\n[safety]\nfence_action = "land"\n', "[safety] key 'fence_action'")
    assert "(allowed: 'rtl', 'report')" in msg


def test_every_problem_of_a_file_is_reported_one_line_each():
    text = (
        BASE.replace("schema = 1", "schema = 1\nfoo = 2")
        .replace("gamma = -2.53", 'gamma = -2.53\norbit_direction = "up"')
        .replace("speed = 35.0", "speed = -35.0")
        + '\n[guidance]\ngraph = "all"\n[sim]\nduration = -1.0\n'
    )
    msg = refuse(text, lines=5)
    for fragment in (
        "'foo'",
        "[guidance] key 'graph'",
        "[sim]",
        "vehicle 1: key 'orbit_direction'",
        "vehicle 2: key 'speed'",
    ):
        assert fragment in msg, (fragment, msg)


def test_more_than_ten_problems_are_counted_not_listed():
    text = "".join(f"extra{k} = 1\n" for k in range(13)) + BASE
    msg = refuse(text, lines=11)
    assert msg.splitlines()[-1] == "bad.toml: and 3 more problems"


def test_refused_vehicle_does_not_make_up_a_missing_leader_or_id():
    # Vehicle 1 (the leader) is refused for its speed: no "no leader" line, no "no vehicle 1" line.
    text = BASE.replace("speed = 28.0", 'speed = "fast"').replace("speed = 35.0", "speed = 35.0\nout_neighbour = 1")
    msg = refuse(text, "vehicle 1: key 'speed'")
    assert "no leader" not in msg and "no vehicle with id" not in msg


def test_every_rule_a_vehicle_breaks_is_its_own_line():
    text = BASE.replace("speed = 35.0", 'speed = -35.0\norbit_radius = 5.0\naircraft = "../x"').replace(
        "gamma = -1.57", ""
    )
    msg = refuse(text, lines=4)
    for fragment in ("key 'speed'", "key 'orbit_radius'", "key 'aircraft'", "missing heading"):
        assert f"bad.toml: vehicle 2: {fragment}" in msg, (fragment, msg)
