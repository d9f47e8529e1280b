"""`mission preflight`'s contingencies, from the autopilot's own parameters: what happens if the
agent dies, if the GCS link is lost, if RC is lost; a no-go where the outcome is unsafe."""

import dataclasses

from mission.preflight.checks import run_checks
from mission.scenario import load_scenario
from tests.conftest import CONFIG

from .test_checks import BUS, GOOD, ID, SCENARIO, params


def lines(facts=GOOD, scenario=SCENARIO, vehicle_id=ID) -> dict:
    return {c.item: c for c in run_checks(facts, BUS, scenario, vehicle_id) if c.item.endswith("lost")}


def with_params(**changes):
    return dataclasses.replace(GOOD, params=params(**changes))


def test_each_contingency_is_stated_from_the_parameters():
    found = lines()
    assert set(found) == {"agent lost", "GCS lost", "RC lost"} and all(c.ok for c in found.values())
    assert (
        "after 3 s without setpoints: loiter at its GUIDED target, 250 m counter-clockwise about (0, 0) at 100 m"
        in (found["agent lost"].found)
    )
    assert found["GCS lost"].found.startswith("FS_GCS_ENABL 0: no GCS failsafe")
    rc = found["RC lost"].found
    assert "FS_SHORT_ACTN 0 (best guess): stays in GUIDED" in rc and "FS_LONG_ACTN 1 (RTL): circles home" in rc


def test_gcs_loss_with_continue_keeps_the_hold_orbit():
    found = lines(with_params(FS_GCS_ENABL=1.0, FS_LONG_ACTN=0.0, SYSID_MYGCS=250.0))["GCS lost"]
    assert (
        found.ok
        and "without heartbeats from system 250" in found.found
        and "keeps its GUIDED hold orbit" in found.found
    )


def test_rtl_at_another_aircrafts_layer_is_no_go():
    # ArduPlane's default RTL_ALTITUDE is 100 m: aircraft 3's layer, but for aircraft 1 (120 m)
    # 100 m is within 20 m of aircraft 3's and 2's (140 m is not, 120 m would be its own).
    facts = dataclasses.replace(with_params(RTL_ALTITUDE=100.0, SYSID_THISMAV=1.0), system_id=1)
    found = lines(facts, vehicle_id=1)
    assert not found["RC lost"].ok and "RTL altitude within min_vertical_separation 20 m of aircraft [3]" in (
        found["RC lost"].found
    )
    assert found["GCS lost"].ok  # FS_GCS_ENABL 0: no RTL from there


def test_a_hold_orbit_outside_the_fence_is_no_go():
    found = lines(with_params(FENCE_RADIUS=200.0))["agent lost"]
    assert not found.ok and "> FENCE_RADIUS 200 m (refused)" in found.found


def test_two_hold_orbits_within_the_vertical_separation_are_no_go():
    # config/fenced.toml: followers 2 and 4 both fly 30 m/s, so both hold 360 m about the target,
    # 30 m apart in altitude (115 m, 145 m); move 4 to 125 m and their hold orbits are 10 m apart.
    fenced = load_scenario(CONFIG / "fenced.toml")
    assert lines(GOOD, fenced, 2)["agent lost"].ok
    vehicles = tuple(dataclasses.replace(v, altitude_m=125.0) if v.id == 4 else v for v in fenced.vehicles)
    crowded = dataclasses.replace(fenced, vehicles=vehicles)
    found = lines(GOOD, crowded, 2)["agent lost"]
    assert not found.ok
    assert "aircraft 4's hold orbit (360 m at 125 m) is within min_vertical_separation 20 m" in found.found


def test_a_guided_target_the_agent_cannot_set_is_no_go():
    found = lines(dataclasses.replace(GOOD, autopilot=99))["agent lost"]  # 12 (PX4) has its own list
    assert not found.ok and "no GUIDED target the agent can set" in found.found
