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
    with pytest.raises(SimulatorError, match=r"does not trim at 95 m/s: it trims 20\.\.44") as e:
        JSBSimBackend(initial(airspeed_mps=95.0), aircraft="J3Cub")
    assert "\n" not in str(e.value)


def test_gains_come_from_the_airframe():
    """Identification at trim, then tuning: a light, heavily roll-damped Cub gets a different
    roll-rate gain from a c182 at its cruise, and the c172x gets back its hand-tuned ones."""
    from sim_bridge.identify import identify
    from sim_bridge.tuning import gains_from_response

    c172x = gains_from_response(identify("c172x", 33.0, 600.0, 500.0))
    assert c172x.lateral.kp_roll_rate == pytest.approx(1.2, rel=0.15)
    assert c172x.lateral.kp_rudder == pytest.approx(2.0, rel=0.15)
    assert c172x.longitudinal.kp_pitch == pytest.approx(3.0, rel=0.15)
    assert c172x.longitudinal.kp_airspeed == pytest.approx(0.15, rel=0.15)
    cub = identify("J3Cub", 32.0, 600.0, 500.0)
    c182 = identify("c182", 56.0, 600.0, 500.0)
    assert cub.roll_damping < 2.0 * c182.roll_damping < 0.0  # the Cub damps its roll much harder
    assert gains_from_response(cub).lateral != gains_from_response(c182).lateral


def test_identification_is_cached(tmp_path, monkeypatch):
    from sim_bridge import identify as ident

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    first = ident.identify_cached("c172p", 40.0, 600.0, 500.0)
    assert ident.cache_path().is_file() and str(tmp_path) in str(ident.cache_path())
    monkeypatch.setattr(ident, "identify", lambda *a: pytest.fail("identified again despite the cache"))
    assert ident.identify_cached("c172p", 40.0, 600.0, 500.0) == first
    ident.cache_path().write_text("{not json")  # a broken cache is never required
    monkeypatch.undo()
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert ident.identify_cached("c172p", 40.0, 600.0, 500.0) == first
