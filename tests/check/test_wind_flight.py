"""The gains certified against the lap forcing by flight: the design wind from 8 directions
through the batch kernel (mission.check.wind_flight)."""

import dataclasses

import pytest

from mission.check import certify
from mission.check.wind_flight import DIRECTIONS, batch_converged, fly_wind_directions, wind_flight_findings
from mission.plan import build_plan
from mission.scenario import load_scenario
from tests.conftest import CONFIG


@pytest.fixture(scope="module")
def plan():
    return build_plan(load_scenario(CONFIG / "wind.toml"))


def test_the_design_wind_is_flown_from_every_direction_and_every_aircraft_converges(plan):
    sc = plan.scenario
    flown = fly_wind_directions(plan, sc.sim.duration_s, sc.sim.dt_s)
    assert len(flown) == DIRECTIONS
    assert sorted(flown) == sorted((sc.wind.from_deg + 45.0 * k) % 360.0 for k in range(8))
    lines = wind_flight_findings(plan, flown, sc.sim.duration_s)
    assert {f.vehicle for f in lines} == {1, 2, 3, 4, 5}
    assert all(f.status == "ok" and "from 8 directions" in f.message for f in lines)
    assert batch_converged(flown) is True


def test_a_run_too_short_to_converge_fails_naming_the_directions(plan):
    flown = fly_wind_directions(plan, 60.0, plan.scenario.sim.dt_s)
    assert batch_converged(flown) is False
    fails = [f for f in wind_flight_findings(plan, flown, 60.0) if f.status == "fail"]
    assert fails and all("with the wind from" in f.message and f.data["missed"] for f in fails)


def test_check_says_which_method_certified_the_gains(plan):
    still = dataclasses.replace(plan, scenario=dataclasses.replace(plan.scenario, wind=None))
    assert fly_wind_directions(still, 60.0, 0.05) == {}
    found = certify(plan)
    note = next(f for f in found if f.check == "wind" and f.vehicle is None)
    assert "by analysis" in note.message and "batch of runs from 8 wind directions at 8 m/s" in note.message
