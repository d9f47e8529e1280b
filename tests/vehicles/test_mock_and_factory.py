"""MockBackend behind the PhysicsBackend seam, the backend factory, URLs and keys."""

import math
import sys

import pytest

from mission.errors import MissionError
from mission.link.frames import EnuFrame
from vehicles.backend import InitialState, PhysicsBackend
from vehicles.errors import BackendUnavailable
from vehicles.mavlink_io import LinkUrlError, parse_url, signing_key
from vehicles.registry import make_backend
from vehicles.scenario_init import initial_state

FRAME = EnuFrame(47.397742, 8.545594, 488.0)


def initial(wind_ne=(0.0, 0.0)) -> InitialState:
    lat, lon, alt = FRAME.to_geodetic(100.0, -50.0, 100.0)
    return InitialState(
        float(lat), float(lon), float(alt), 488.0, math.pi / 2, 25.0, math.radians(30), math.radians(10), wind_ne
    )


def run(backend, seconds, dt=0.02):
    for _ in range(int(round(seconds / dt))):
        backend.step(dt)
    return backend.state()


def test_mock_implements_the_protocol_and_starts_where_told():
    backend = make_backend("mock", initial())
    methods = [m for m, v in vars(PhysicsBackend).items() if callable(v) and not m.startswith("_")]
    assert len(methods) == 8 and all(callable(getattr(backend, m)) for m in methods)
    s = backend.state()
    assert s.time_s == 0.0
    assert FRAME.to_enu(s.lat_deg, s.lon_deg, s.alt_m) == pytest.approx((100.0, -50.0, 100.0), abs=1e-6)
    assert (s.yaw_rad, s.airspeed_mps, s.ve_mps) == pytest.approx((math.pi / 2, 25.0, 25.0))


def test_mock_turn_rate_command_is_held_within_the_weak_side():
    backend = make_backend("mock", initial())
    backend.command_turn_rate(1.0)  # hard right: only 10 deg of bank available
    s = run(backend, 2.0)
    assert math.degrees(s.roll_rad) == pytest.approx(10.0)
    expected = 9.80665 * math.tan(math.radians(10)) / 25.0
    assert (s.pitchspeed_radps * math.sin(s.roll_rad) + s.yawspeed_radps * math.cos(s.roll_rad)) == pytest.approx(
        expected, rel=1e-3
    )
    backend.set_bank_limits(math.radians(30), math.radians(20))
    s = run(backend, 1.0)
    assert math.degrees(s.roll_rad) == pytest.approx(20.0)


def test_mock_altitude_and_speed_slew_and_wind_moves_the_ground_track():
    backend = make_backend("mock", initial(wind_ne=(5.0, 0.0)))
    backend.command_altitude(initial().alt_m + 20.0)
    backend.command_airspeed(28.0)
    s = run(backend, 30.0)
    assert s.alt_m == pytest.approx(initial().alt_m + 20.0, abs=0.1)
    assert s.airspeed_mps == pytest.approx(28.0)
    assert s.vn_mps == pytest.approx(5.0) and s.groundspeed_mps == pytest.approx(math.hypot(28.0, 5.0))
    assert s.time_s == pytest.approx(30.0)


def test_factory_names_unknown_and_missing_backends(monkeypatch):
    with pytest.raises(BackendUnavailable, match="unknown backend 'xplane'"):
        make_backend("xplane", initial())
    monkeypatch.setitem(sys.modules, "sim_bridge.backend", None)  # import now fails
    with pytest.raises(BackendUnavailable, match="jsbsim.*not available") as info:
        make_backend("jsbsim", initial())
    assert isinstance(info.value, MissionError)


def test_scenario_initial_state_uses_the_origin_and_heading():
    from mission.scenario import load_scenario
    from tests.conftest import CONFIG

    scenario = load_scenario(CONFIG / "case1.toml")
    spec = scenario.vehicle(2)
    init = initial_state(scenario, 2)
    frame = EnuFrame.from_origin(scenario.world.origin)
    assert frame.to_enu(init.lat_deg, init.lon_deg, init.alt_m) == pytest.approx(
        (*spec.position_m, spec.altitude_m), abs=1e-6
    )
    assert math.degrees(init.yaw_rad) % 360 == pytest.approx(spec.course_deg)
    with pytest.raises(MissionError, match="no vehicle with id 99"):
        initial_state(scenario, 99)


@pytest.mark.parametrize(
    "url, kind, port",
    [
        ("udpin:127.0.0.1:0", "udpin", 0),
        ("udp:0.0.0.0:14550", "udpin", 14550),
        ("udpout:10.0.0.2:14550", "udpout", 14550),
        ("tcpin:127.0.0.1:5760", "tcpin", 5760),
    ],
)
def test_urls_in_pymavlink_form(url, kind, port):
    parsed = parse_url(url)
    assert (parsed.kind, parsed.port) == (kind, port)


@pytest.mark.parametrize("bad", ["udpin:127.0.0.1", "radio:/dev/ttyS0:57600", "udpout:127.0.0.1:0", "udpin:h:70000"])
def test_bad_urls_are_refused_with_the_url_in_the_message(bad):
    with pytest.raises(LinkUrlError, match="MAVLink URL"):
        parse_url(bad)


def test_signing_key_is_sha256_of_the_passphrase_as_mavproxy():
    import hashlib

    assert signing_key("ab" * 32) == hashlib.sha256(b"ab" * 32).digest()  # 64 hex digits: a passphrase too
    assert len(signing_key("my passphrase")) == 32
    assert signing_key("x") != signing_key("y")
