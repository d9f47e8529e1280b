"""Physical bounds on every scenario number (docs/reference/scenario.md#bounds): a value that is
meaningful but absurd is one clear line naming the file, vehicle and key, never an infinity that
loads, a numpy traceback, a warning or a run that never ends."""

import datetime
import math
import subprocess
import sys
import tomllib
import warnings

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mission.errors import ScenarioError
from mission.scenario import scenario_from_dict, scenario_from_toml
from mission.scenario.bounds import MAX_STEPS, SECTION_BOUNDS, TURN_RATE_BOUNDS
from mission.scenario.raw import SECTION_KEYS

BASE = """
schema = 1
[world]
target = [0.0, 0.0]
origin = { lat = 47.0, lon = 8.0, alt = 400.0 }
[sim]
duration = 30.0
dt = 0.01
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

# The cases: each loaded with infinite limits, crashed the tools or hung them.
ABSURD = {
    "tiny speed, steep bank": (
        BASE.replace("speed = 35.0", "speed = 1e-306\nbank_limits_deg = [89.9999, 89.9999]").replace(
            "turn_rate_limits = [-8.0, 4.0]", "bank_limits_deg = [30.0, 30.0]"
        ),
        "vehicle 2: key 'speed'",
    ),
    "huge speed": (BASE.replace("speed = 35.0", "speed = 1e300"), "vehicle 2: key 'speed'"),
    "tiny orbit": (BASE.replace("orbit_radius = 20.0", "orbit_radius = 1e-300"), "vehicle 1: key 'orbit_radius'"),
    "overflowing steps": (
        BASE.replace("duration = 30.0", "duration = 1e300").replace("dt = 0.01", "dt = 1e-300"),
        "[sim] key 'duration'",
    ),
    "endless run": (BASE.replace("duration = 30.0", "duration = 1e9").replace("dt = 0.01", "dt = 1e-6"), "[sim]"),
    "far position": (BASE.replace("[34.0, -5.0]", "[1e300, -5.0]"), "vehicle 2: key 'position'"),
}


@pytest.mark.parametrize("case", sorted(ABSURD))
def test_each_absurd_value_is_one_line_naming_its_key(case):
    text, where = ABSURD[case]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a leaked numpy RuntimeWarning fails the test
        with pytest.raises(ScenarioError) as info:
            scenario_from_toml(text, source="bad.toml")
    lines = str(info.value).splitlines()
    assert all(line.startswith("bad.toml: ") for line in lines), lines
    assert any(where in line and "must be" in line or "steps" in line for line in lines), lines
    assert len(lines) <= 2, lines  # the duration and dt of one [sim] are reported together


def test_step_cap_is_stated_and_counts_duration_over_dt():
    ok = BASE.replace("duration = 30.0", "duration = 1000.0").replace("dt = 0.01", f"dt = {1000.0 / MAX_STEPS}")
    assert scenario_from_toml(ok, source="ok.toml").sim.dt_s == pytest.approx(1e-4)
    over = ok.replace(f"dt = {1000.0 / MAX_STEPS}", f"dt = {1000.0 / MAX_STEPS / 2}")
    with pytest.raises(ScenarioError, match=r"\[sim\] keys 'duration' and 'dt'.*at most 10,000,000"):
        scenario_from_toml(over, source="bad.toml")


def test_derived_turn_rate_is_bounded_too():
    # Each number is in bounds, but 89 degrees at 0.5 m/s is a turn rate of over 1000 rad/s.
    text = BASE.replace("speed = 35.0", "speed = 0.5\nbank_limits_deg = [89.0, 89.0]").replace(
        "turn_rate_limits = [-8.0, 4.0]", "bank_limits_deg = [30.0, 30.0]"
    )
    with pytest.raises(ScenarioError, match=r"vehicle 2: key 'bank_limits_deg': turn-rate limits .* at 0.5 m/s"):
        scenario_from_toml(text, source="bad.toml")


def test_all_problems_of_a_file_are_listed_at_once():
    text = BASE.replace("speed = 35.0", "speed = 1e300").replace("[2.0, 1.0]", "[2.0, -1e9]")
    text = text.replace("dt = 0.01", "dt = 1e-9")
    with pytest.raises(ScenarioError) as info:
        scenario_from_toml(text, source="bad.toml")
    msg = str(info.value)
    assert "vehicle 2: key 'speed'" in msg and "vehicle 1: key 'position'" in msg and "[sim] key 'dt'" in msg, msg


# --- the loader never raises anything but ScenarioError ----------------------------------------

_toml_scalar = st.one_of(
    st.booleans(),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.datetimes(timezones=st.none() | st.just(datetime.UTC)),
    st.dates(),
    st.times(),
)
_toml_value = st.recursive(
    _toml_scalar,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
    max_leaves=6,
)
_numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-(10**20), 10**20))
_number_or_pair = _numbers | st.lists(_numbers, min_size=0, max_size=3)
_slots = [(section, key) for section, keys in SECTION_KEYS.items() for key in sorted(keys)]


def _set(raw: dict, section: str, key: str, value) -> None:
    """raw[section][key] = value, the table made anew where an earlier draw replaced it."""
    if section == "":
        raw[key] = value
        return
    if section == "vehicle":
        if not (
            isinstance(raw.get("vehicle"), list) and len(raw["vehicle"]) > 1 and isinstance(raw["vehicle"][1], dict)
        ):
            raw["vehicle"] = tomllib.loads(BASE)["vehicle"]
        table = raw["vehicle"][1]
    else:
        table = raw
        for part in section.split("."):
            if not isinstance(table.get(part), dict):
                table[part] = {}
            table = table[part]
    table[key] = value


def _within_bounds(s) -> None:
    """A scenario that loads has every number finite and inside its bounds."""
    lo, hi, _ = TURN_RATE_BOUNDS
    sim = SECTION_BOUNDS["sim"]
    assert sim["dt"][0] <= s.sim.dt_s <= s.sim.duration_s <= sim["duration"][1]
    assert s.sim.duration_s / s.sim.dt_s <= MAX_STEPS
    for v in s.vehicles:
        vb = SECTION_BOUNDS["vehicle"]
        assert vb["speed"][0] <= v.speed_mps <= vb["speed"][1]
        assert all(lo <= abs(u) <= hi for u in v.turn_rate_limits), v
        assert all(math.isfinite(b) and 0 < b < 90 for b in v.bank_limits_deg), v
        assert all(abs(p) <= vb["position"][1] for p in v.position_m)
        assert v.orbit_radius_m is None or vb["orbit_radius"][0] <= v.orbit_radius_m <= vb["orbit_radius"][1]


def _load_or_refuse(raw: dict) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nor a numpy warning on the way
        try:
            scenario = scenario_from_dict(raw, source="fuzz.toml")
        except ScenarioError as exc:
            assert str(exc) and all(line.startswith("fuzz.toml: ") for line in str(exc).splitlines()), str(exc)
            return
    _within_bounds(scenario)


@settings(max_examples=200, suppress_health_check=[HealthCheck.too_slow])
@given(slots=st.lists(st.sampled_from(_slots), min_size=1, max_size=3), data=st.data())
def test_any_value_for_any_key_loads_within_bounds_or_is_a_scenario_error(slots, data):
    raw = tomllib.loads(BASE)
    for section, key in slots:
        _set(raw, section, key, data.draw(_toml_value | _number_or_pair, label=f"{section}.{key}"))
    _load_or_refuse(raw)


_PAIRS = {"target", "position", "turn_rate_limits", "bank_limits_deg"}
_number_slots = [(section, key) for section, key in _slots if section]


@settings(max_examples=300, suppress_health_check=[HealthCheck.too_slow])
@given(slots=st.lists(st.sampled_from(_number_slots), min_size=1, max_size=2), data=st.data())
def test_any_number_for_any_key_loads_within_bounds_or_is_a_scenario_error(slots, data):
    # Most arbitrary values are of the wrong type; numbers are where the bounds are exercised.
    raw = tomllib.loads(BASE)
    for section, key in slots:
        shape = st.lists(_numbers, min_size=2, max_size=2) if key in _PAIRS else _numbers
        _set(raw, section, key, data.draw(shape, label=f"{section}.{key}"))
    _load_or_refuse(raw)


# --- the commands that read a scenario: one line, exit 2, promptly ------------------------------


def _mission(*args, timeout=60):
    return subprocess.run([sys.executable, "-m", "mission.cli", *args], capture_output=True, text=True, timeout=timeout)


@pytest.mark.integration
@pytest.mark.parametrize("case", sorted(ABSURD))
def test_sim_check_and_swarm_refuse_absurd_scenarios_with_one_line(case, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(ABSURD[case][0])
    for command in ("sim", "check", "swarm"):
        r = _mission(command, str(path))
        assert r.returncode == 2, (command, r.stderr)
        assert "Traceback" not in r.stderr and "Warning" not in r.stderr, (command, r.stderr)
        assert f"mission {command}: error: {path}: " in r.stderr, (command, r.stderr)


@pytest.mark.integration
def test_command_line_run_length_has_the_same_bounds(tmp_path):
    path = tmp_path / "ok.toml"
    path.write_text(BASE)
    for command in ("sim", "check"):
        r = _mission(command, str(path), "--duration", "1e5", "--dt", "1e-6")
        assert r.returncode == 2 and "steps" in r.stderr and "Traceback" not in r.stderr, (command, r.stderr)
    r = _mission("swarm", str(path), "--duration", "1e300")
    assert r.returncode == 2 and "--duration" in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_the_documented_bounds_are_the_loaders():
    from tests.conftest import ROOT

    text = (ROOT / "docs" / "reference" / "scenario.md").read_text(encoding="utf-8")
    for section, keys in SECTION_BOUNDS.items():
        table = "[[vehicle]]" if section == "vehicle" else f"[{section.split('.')[0]}]"
        for key, (lo, hi, _unit) in keys.items():
            shown = f"origin.{key}" if section == "world.origin" else key
            row = [line for line in text.splitlines() if line.startswith(f"| `{table}` |") and f"`{shown}`" in line]
            assert row, (section, key)
            assert f"[{lo:g}, {hi:g}]".replace("e+0", "e").replace("e-0", "e-") in row[0], (row[0], lo, hi)
    assert f"{MAX_STEPS:,}" in text and f"{TURN_RATE_BOUNDS[0]:g} to {TURN_RATE_BOUNDS[1]:g}" in text
