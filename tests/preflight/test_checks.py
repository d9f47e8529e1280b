"""The go/no-go checks as pure functions of a facts record: each no-go provoked in turn."""

import dataclasses
from pathlib import Path

import pytest

import mission.scenario
from mission.preflight import BusFacts, VehicleFacts, run_checks
from mission.preflight.checks import firmware_text, go
from mission.scenario import load_scenario

BUILTIN = Path(mission.scenario.__file__).with_name("builtin.toml")
SCENARIO = load_scenario(BUILTIN)  # [safety]: circle and altitude fence, RTL; FS_LONG RTL
SAFETY = SCENARIO.safety
ID = 3  # banks 35 deg left, 12 deg right
SPEC = SCENARIO.vehicle(ID)

GOOD_PARAMS = {
    "SYSID_THISMAV": 3.0,
    "ROLL_LIMIT_DEG": 45.0,
    "AIRSPEED_MIN": SPEC.speed_mps - 5.0,
    "AIRSPEED_MAX": SPEC.speed_mps + 5.0,
    "FS_LONG_ACTN": 1.0,
    "FS_LONG_TIMEOUT": SAFETY.fs_long_timeout,
    "FENCE_ENABLE": 1.0,
    "FENCE_TYPE": 11.0,  # max alt + circle + min alt
    "FENCE_ACTION": 1.0,
    "FENCE_RADIUS": SAFETY.fence_radius,
    "FENCE_ALT_MIN": SAFETY.fence_alt_min,
    "FENCE_ALT_MAX": SAFETY.fence_alt_max,
    # the contingencies (mission.preflight.contingency): ArduPlane's defaults, RTL at its own layer
    "WP_LOITER_RAD": 60.0,
    "RTL_RADIUS": 0.0,
    "RTL_ALTITUDE": SPEC.altitude_m,
    "FS_GCS_ENABL": 0.0,
    "SYSID_MYGCS": 255.0,
    "THR_FAILSAFE": 1.0,
    "FS_SHORT_ACTN": 0.0,
    "FS_SHORT_TIMEOUT": 1.5,
}
GOOD = VehicleFacts(
    url="/dev/ttyAMA0,921600",
    system_id=ID,
    mav_type=1,
    autopilot=3,
    flight_sw_version=(4 << 24) | (5 << 16) | (7 << 8) | 255,
    params=GOOD_PARAMS,
    gps_fix_type=3,
    gps_satellites=14,
    home=(47.397742, 8.545594, 488.0),
    frames_signed=True,
    unsigned_command_answered=False,
    key_given=True,
)
BUS = BusFacts("tcp/127.0.0.1:7447 (swarm 'default')", True, alive_ids=frozenset({1, 2}))


def params(**changes) -> dict:
    out = dict(GOOD_PARAMS)
    for name, value in changes.items():
        if value is None:
            out.pop(name)
        else:
            out[name] = value
    return out


def no_go(facts=GOOD, bus=BUS, scenario=SCENARIO, vehicle_id=ID):
    return [c for c in run_checks(facts, bus, scenario, vehicle_id) if not c.ok]


def test_a_well_set_up_aircraft_is_go_on_every_line():
    checks = run_checks(GOOD, BUS, SCENARIO, ID)
    assert go(checks), [c.line() for c in checks if not c.ok]
    assert {c.item for c in checks} >= {
        "fixed-wing", "firmware", "system id", "roll limit", "airspeed", "GPS", "home",
        "failsafe", "failsafe time", "fence", "signing", "bus",
    }  # fmt: skip
    assert all(c.line().startswith("GO ") for c in checks)


@pytest.mark.parametrize(
    "change, item, found, expected",
    [
        (dict(system_id=5), "system id", "heartbeat from 5", "3 (the scenario id"),
        (dict(params=params(SYSID_THISMAV=7.0)), "system id", "SYSID_THISMAV 7", "3 (the scenario id"),
        (dict(params=params(ROLL_LIMIT_DEG=30.0)), "roll limit", "ROLL_LIMIT_DEG 30", ">= 35 deg"),
        (dict(params=params(FENCE_ENABLE=0.0)), "fence", "FENCE_ENABLE 0", "FENCE_ENABLE 1"),
        (dict(params=params(FENCE_TYPE=2.0)), "fence", "FENCE_TYPE 2", "bits 11"),
        (
            dict(params=params(FENCE_RADIUS=9000.0)),
            "fence",
            "FENCE_RADIUS 9000 m",
            f"FENCE_RADIUS {SAFETY.fence_radius:g} m",
        ),
        (dict(params=params(FENCE_ACTION=0.0)), "fence", "FENCE_ACTION 0", "FENCE_ACTION 1 (rtl"),
        (dict(params=params(FENCE_ENABLE=None, FENCE_TYPE=None)), "fence", "no FENCE_ENABLE", "FENCE_ENABLE 1"),
        (dict(params=params(FS_LONG_ACTN=0.0)), "failsafe", "FS_LONG_ACTN 0 (loiter)", "FS_LONG_ACTN 1 (rtl"),
        (
            dict(params=params(FS_LONG_TIMEOUT=99.0)),
            "failsafe time",
            "FS_LONG_TIMEOUT 99 s",
            f"{SAFETY.fs_long_timeout:g} s",
        ),
        (dict(unsigned_command_answered=True, frames_signed=False), "signing", "frames unsigned", "signing on"),
        (dict(key_given=False), "signing", "no --signing-key given", "signing on"),
        (dict(bad_signatures=12), "signing", "12 frames failed", "signing on"),
        (dict(mav_type=2), "fixed-wing", "MAV_TYPE 2", "MAV_TYPE 1"),
        (dict(autopilot=99), "firmware", "MAV_AUTOPILOT 99", "ArduPilot"),
        (dict(flight_sw_version=(3 << 24) | (9 << 16) | 255), "firmware", "3.9.0 official", "4.x or later"),
        (dict(flight_sw_version=None), "firmware", "no AUTOPILOT_VERSION", "AUTOPILOT_VERSION"),
        (dict(gps_fix_type=2), "GPS", "fix_type 2", "3-D fix"),
        (dict(home=None), "home", "no HOME_POSITION", "home position"),
    ],
)
def test_each_no_go_says_what_was_found_and_what_was_expected(change, item, found, expected):
    bad = no_go(dataclasses.replace(GOOD, **change))
    # not ArduPilot: no GUIDED target the agent can set, so the dead-agent contingency is a no-go too
    also = ["agent lost"] if change.get("autopilot", 3) != 3 else []
    assert [c.item for c in bad] == [item, *also]
    assert found in bad[0].found and expected in bad[0].expected
    assert bad[0].line().startswith("NO-GO") and "found" in bad[0].line() and "expected" in bad[0].line()


@pytest.mark.parametrize("lo, hi", [(10.0, 20.0), (30.0, 40.0)])
def test_scenario_speed_outside_the_autopilots_airspeed_range(lo, hi):
    bad = no_go(dataclasses.replace(GOOD, params=params(AIRSPEED_MIN=lo, AIRSPEED_MAX=hi)))
    assert [c.item for c in bad] == ["airspeed"]
    assert f"AIRSPEED_MIN {lo:g}" in bad[0].found and f"{SPEC.speed_mps:g} m/s" in bad[0].expected


def test_older_firmware_names_are_read():
    old = params(ROLL_LIMIT_DEG=None, LIM_ROLL_CD=4500.0, AIRSPEED_MIN=None, AIRSPEED_MAX=None)
    old.update(ARSPD_FBW_MIN=SPEC.speed_mps - 5.0, ARSPD_FBW_MAX=SPEC.speed_mps + 5.0)
    assert no_go(dataclasses.replace(GOOD, params=old)) == []
    old["LIM_ROLL_CD"] = 3000.0  # 30 deg < 35
    assert [c.item for c in no_go(dataclasses.replace(GOOD, params=old))] == ["roll limit"]


def test_our_vehicles_per_side_roll_limits_are_checked_side_by_side():
    ours = params(ROLL_LIMIT_DEG=None, CN_ROLL_LFT_DEG=35.0, CN_ROLL_RGT_DEG=12.0)
    assert no_go(dataclasses.replace(GOOD, params=ours)) == []
    ours["CN_ROLL_RGT_DEG"] = 10.0
    (bad,) = no_go(dataclasses.replace(GOOD, params=ours))
    assert bad.item == "roll limit" and "CN_ROLL_RGT_DEG 10" in bad.found and "12 right" in bad.expected


def test_missing_roll_limit_parameter_is_a_no_go():
    (bad,) = no_go(dataclasses.replace(GOOD, params=params(ROLL_LIMIT_DEG=None)))
    assert bad.item == "roll limit" and "no ROLL_LIMIT_DEG or LIM_ROLL_CD" in bad.found


def test_bus_unreachable_or_id_already_present():
    (bad,) = no_go(bus=BusFacts("tcp/127.0.0.1:1", False, error="Unable to connect"))
    assert bad.item == "bus" and "unreachable (Unable to connect)" in bad.found
    (bad,) = no_go(bus=dataclasses.replace(BUS, alive_ids=frozenset({1, 3})))
    assert bad.item == "bus" and "present [1, 3]" in bad.found and "aircraft 3 not yet present" in bad.expected
    assert all(c.item != "bus" for c in run_checks(GOOD, None, SCENARIO, ID))  # not asked: no line


def test_no_heartbeat_makes_every_vehicle_line_a_no_go_with_the_reason():
    silent = VehicleFacts(url="udpout:127.0.0.1:9", note="nothing heard in 3 s")
    bad = no_go(silent)
    assert {c.item for c in bad} >= {"link", "fixed-wing", "firmware", "system id", "roll limit", "signing"}
    assert all("nothing heard in 3 s" in c.found for c in bad if c.item in ("link", "firmware", "roll limit"))


def test_a_scenario_without_safety_asks_no_fence_but_still_a_failsafe():
    plain = dataclasses.replace(SCENARIO, safety=type(SCENARIO.safety)())
    facts = dataclasses.replace(GOOD, params=params(FENCE_ENABLE=0.0, FS_LONG_ACTN=2.0, FS_LONG_TIMEOUT=5.0))
    assert no_go(facts, scenario=plain) == []
    bad = no_go(dataclasses.replace(GOOD, params=params(FS_LONG_ACTN=None)), scenario=plain)
    assert [c.item for c in bad] == ["failsafe", "RC lost"]  # and so what RC loss leads to is unknown


def test_home_line_says_how_far_home_is_from_the_scenario_origin():
    away = dataclasses.replace(GOOD, home=(47.397742 + 0.009, 8.545594, 488.0))  # ~1 km north
    (home,) = [c for c in run_checks(away, BUS, SCENARIO, ID) if c.item == "home"]
    assert home.ok and "(1001 m from the scenario origin)" in home.found


def test_firmware_version_text():
    assert firmware_text((4 << 24) | (6 << 16) | (2 << 8) | 255) == "4.6.2 official"
    assert firmware_text((4 << 24) | (7 << 16) | (0 << 8) | 128) == "4.7.0 beta"
