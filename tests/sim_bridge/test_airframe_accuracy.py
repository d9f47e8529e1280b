"""Every airframe the shipped table lists as flown meets issue 12's figures when flown now:
turn rate within 2% of g*tan(phi)/V at 30° and on a 20°/35° asymmetric limit, the limit held
within 0.5°, altitude within ±3 m through the roll and the turn (sim_bridge.survey's flight,
~120 s of simulated time at its cruise speed). The refused ones say why in one line."""

import pytest

from sim_bridge import airframes, survey
from sim_bridge.backend import JSBSimBackend
from sim_bridge.errors import SimulatorError

from .conftest import initial

FLOWN = sorted(n for n, row in airframes.table().items() if row.get("flies"))


def test_the_table_lists_at_least_five_light_singles():
    assert {"c172x", "c172p", "c172r", "J3Cub", "c182"} <= set(FLOWN)


@pytest.mark.slow
@pytest.mark.parametrize("name", FLOWN)
def test_listed_airframe_meets_the_figures(name):
    row = airframes.table()[name]
    legs = survey.accuracy_flight(name, row["cruise_mps"])["legs"]
    for leg in ("left30", "right_limit", "left_limit"):
        got = legs[leg]
        assert abs(got["turn_rate_error"]) <= survey.RATE_TOL, (leg, got)
        assert abs(got["bank_error_deg"]) <= survey.BANK_TOL_DEG, (leg, got)
        assert got["alt_excursion_m"] <= survey.ALT_TOL_M, (leg, got)


@pytest.mark.parametrize("name, why", [("Camel", "misses: turn rate"), ("pa28", "altitude"), ("pc7", "trims at no")])
def test_surveyed_refusals_are_one_line(name, why):
    with pytest.raises(SimulatorError, match=why) as e:
        JSBSimBackend(initial(airspeed_mps=40.0), aircraft=name)
    assert "\n" not in str(e.value)


def test_a_speed_outside_the_table_range_is_refused_before_any_trim():
    with pytest.raises(SimulatorError, match=r"trims 44\.\.68 m/s"):
        airframes.check_flyable("c182", 35.0, 30.0, 30.0)
    with pytest.raises(SimulatorError, match="holds banks up to"):
        airframes.check_flyable("c172p", 40.0, 60.0, 30.0)
    airframes.check_flyable("c172p", 40.0, 35.0, 20.0)
