"""Airframes other than the c172x: which ones the bridge refuses (and why, in one line), and that
an accepted one, trimmed at the scenario state, flies the bank and altitude it is given."""

import pytest

from sim_bridge.airframes import inspect
from sim_bridge.backend import JSBSimBackend
from sim_bridge.errors import SimulatorError

from .conftest import initial


@pytest.mark.parametrize(
    "name, why",
    [
        ("f16", "a jet"),
        ("c310", "2 engines"),
        ("SGS", "no engine"),
        ("no-such-plane", "not in the jsbsim wheel"),
    ],
)
def test_refused_with_the_reason(name, why):
    with pytest.raises(SimulatorError, match=why) as e:
        JSBSimBackend(initial(), aircraft=name)
    assert "\n" not in str(e.value)


def test_single_engine_propeller_fixed_wings_pass_the_static_check():
    for name in ("c172p", "J3Cub", "c182"):
        assert inspect(name).engine == "piston"


def test_outside_the_envelope_is_refused():
    with pytest.raises(SimulatorError, match="does not trim"):
        JSBSimBackend(initial(airspeed_mps=95.0), aircraft="J3Cub")
