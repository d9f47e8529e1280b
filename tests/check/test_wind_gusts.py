"""`mission check`'s gust margin in ground mode: the airspeed range must leave the hold room for
the scenario's turbulence beyond ``v -+ w`` (WARN under 2 sigma_u, FAIL under 1)."""

import dataclasses
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mission.check.wind import wind_checks
from mission.plan import build_plan
from mission.plan.wind_feasibility import GUST_FAIL_SIGMAS, GUST_WARN_SIGMAS, wind_side
from mission.scenario import load_scenario
from mission.sim.wind_scenes import with_wind
from tests.conftest import CONFIG
from vehicles.turbulence import dryden_parameters


def _by_vehicle(findings):
    return {f.vehicle: f for f in findings if f.vehicle is not None}


def test_the_benchmarks_worst_case_is_refused_with_its_numbers():
    # config/realistic.toml at w/V 0.3 (7.5 m/s) in moderate turbulence, ranges 0.6..1.4 x speed:
    # aircraft 3 (22 m/s, 130 m) has 13.2..30.8 against 14.5..29.5, 1.3 m/s of headroom
    sc = with_wind(load_scenario(CONFIG / "realistic.toml"), 7.5, 0.0, "moderate", 1, "ground", (0.6, 1.4))
    found = _by_vehicle(wind_checks(build_plan(sc)))
    sigma = dryden_parameters("moderate", 130.0)[0]
    f = found[3]
    assert f.status == "fail" and f.data["gust_sigma"] == pytest.approx(sigma, rel=1e-12)
    assert f.data["gust_headroom"] == pytest.approx(1.3, abs=1e-9)
    assert f.data["airspeed_needed_gusts"] == pytest.approx([14.5 - 2 * sigma, 29.5 + 2 * sigma])
    assert f"moderate turbulence (sigma_u {sigma:.2f} m/s at 130 m)" in f.message
    assert "airspeed_range is [13.2, 30.8]: 1.3 m/s beyond 14.5..29.5 m/s = 0.66 sigma" in f.message
    # the leader (25 m/s: 2.5 m/s of headroom, 1.2 sigma) warns; the 30 and 36 m/s aircraft pass
    assert found[1].status == "warn" and {found[v].status for v in (2, 4, 5)} == {"ok"}


def test_light_turbulence_lets_the_same_scene_through_with_a_warning():
    sc = with_wind(load_scenario(CONFIG / "realistic.toml"), 7.5, 0.0, "light", 1, "ground", (0.6, 1.4))
    found = _by_vehicle(wind_checks(build_plan(sc)))
    assert found[3].status == "warn" and "(on a bound" in found[3].message
    assert all(f.status != "fail" for f in found.values())


def test_the_margin_is_ground_mode_only():
    sc = with_wind(load_scenario(CONFIG / "realistic.toml"), 7.5, 0.0, "moderate", 1, "air", (0.6, 1.4))
    assert all("gust_sigma" not in f.data for f in wind_checks(build_plan(sc)))


@settings(max_examples=60, deadline=None)
@given(
    speed=st.floats(15.0, 40.0),
    ratio=st.floats(0.0, 0.35),
    lo=st.floats(0.4, 0.95),
    hi=st.floats(1.05, 1.8),
    level=st.sampled_from(["light", "moderate", "severe"]),
    altitude=st.floats(20.0, 400.0),
)
def test_the_verdict_follows_the_headroom_in_sigmas(speed, ratio, lo, hi, level, altitude):
    sc = load_scenario(CONFIG / "wind.toml")
    spec = dataclasses.replace(sc.vehicles[0], speed_mps=speed, airspeed_range_mps=(lo * speed, hi * speed),
                               altitude_m=altitude)  # fmt: skip
    w = ratio * speed
    omega = 0.001  # a wide orbit: the airspeed rate never limits here
    steady = wind_side(spec, 1, omega, w, "ground")
    gusty = wind_side(spec, 1, omega, w, "ground", level)
    if not steady.ok:  # the steady need fails first, turbulence or not
        assert not gusty.ok and gusty.why == steady.why
        return
    sigma = dryden_parameters(level, altitude)[0]
    k = min(speed - w - lo * speed, hi * speed - speed - w) / sigma
    assert math.isclose(gusty.data["gust_sigmas"], k, rel_tol=1e-9)
    assert gusty.ok == (k >= GUST_FAIL_SIGMAS)
    assert gusty.warn == (GUST_FAIL_SIGMAS <= k < GUST_WARN_SIGMAS)
