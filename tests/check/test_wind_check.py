"""`mission check` in wind: the airspeed range and rate (ground mode), R_min (air mode)."""

import dataclasses
import math

import pytest

from mission.check.wind import wind_checks
from mission.guidance.wind import crab, wind_vector_enu
from mission.plan import build_plan
from mission.scenario import load_scenario
from tests.conftest import CONFIG


def _plan(mode="ground", design=8.0, airspeed=None, turbulence="none"):
    sc = load_scenario(CONFIG / "wind.toml")
    sc = dataclasses.replace(
        sc,
        wind=dataclasses.replace(sc.wind, design_speed_mps=design, turbulence=turbulence),
        guidance=dataclasses.replace(sc.guidance, wind_mode=mode),
    )
    if airspeed is not None:
        sc = dataclasses.replace(sc, vehicles=tuple(
            dataclasses.replace(v, airspeed_range_mps=airspeed(v)) for v in sc.vehicles))  # fmt: skip
    return build_plan(sc)


def _by_vehicle(findings):
    return {f.vehicle: f for f in findings if f.vehicle is not None}


def test_wind_scenario_passes_in_ground_mode_in_steady_air():
    found = _by_vehicle(wind_checks(_plan()))
    assert {f.status for f in found.values()} == {"ok"} and set(found) == {1, 2, 3, 4, 5}
    assert all("turbulence" not in f.message and "gust_sigma" not in f.data for f in found.values())


def test_a_narrow_airspeed_range_fails_naming_vehicle_wind_and_airspeeds():
    found = _by_vehicle(wind_checks(_plan(airspeed=lambda v: (0.9 * v.speed_mps, 1.5 * v.speed_mps))))
    f = found[3]
    assert f.status == "fail" and "8 m/s design wind" in f.message and "14.0..30.0 m/s" in f.message
    assert f.data["airspeed_needed"] == [14.0, 30.0]


def test_air_mode_fails_an_orbit_smaller_than_r_min_on_its_side():
    found = _by_vehicle(wind_checks(_plan(mode="air", design=20.0)))
    f = found[1]  # leader, 25 m/s, CCW (left, 30 deg), R 300: (25 + 20)^2 / (g tan 30) = 358 m
    assert f.status == "fail" and "at least 358 m on its left side" in f.message
    assert found[4].data["r_min"] == pytest.approx((30 + 20) ** 2 / (9.80665 * math.tan(math.radians(35))), rel=1e-9)


def test_the_rate_bound_is_the_feed_forward_peak_over_a_lap():
    v, omega, w = 22.0, 0.0833, 8.0
    wx, wy = wind_vector_enu(w, 0.0)
    peak = max(v * omega * crab(v, math.cos(t), math.sin(t), wx, wy)[2] for t in [k * 0.001 for k in range(6284)])
    assert peak == pytest.approx(omega * w, rel=1e-4)
