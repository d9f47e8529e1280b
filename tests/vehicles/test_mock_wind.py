"""The mock vehicle in the scenario's wind: steady wind, the same Dryden turbulence as the batch
simulator, and the WIND (168) message an autopilot's own estimator would send."""

import dataclasses
import math

import numpy as np
import pytest

from mission.scenario import load_scenario
from tests.conftest import CONFIG
from tests.link.conftest import ORIGIN, make_initial, port_of, start_vehicle
from tests.link.raw_station import RawStation
from tests.vehicles.test_endpoint_parts import roundtrip, snap
from tests.vehicles.test_mock_and_factory import initial, run
from vehicles.endpoint import telemetry
from vehicles.px4 import streams as px4_streams
from vehicles.px4.endpoint import Px4Endpoint
from vehicles.registry import make_backend
from vehicles.scenario_init import initial_state
from vehicles.turbulence import dryden_parameters


def test_scenario_wind_reaches_the_initial_state():
    sc = load_scenario(CONFIG / "wind.toml")
    init = initial_state(sc, 3)
    east, north = sc.wind.velocity_enu
    assert init.wind_ne_mps == pytest.approx((north, east))
    assert (init.turbulence, init.turbulence_seed, init.vehicle_id) == ("light", 1, 3)
    assert initial_state(sc, 3, (1.0, 2.0)).wind_ne_mps == (1.0, 2.0)  # --wind overrides


def test_wind_message_is_the_estimate_from_the_wind_triangle():
    backend = make_backend("mock", initial(wind_ne=(-3.0, 4.0)))  # 3 m/s south, 4 east: towards the ESE...
    s = run(backend, 5.0)
    m = roundtrip(telemetry.wind(snap(state=s)))
    assert m.speed == pytest.approx(5.0, abs=1e-3) and m.speed_z == 0.0
    # ...so it comes FROM the north-west, 306.87 deg, sent as ArduPlane does, unwrapped:
    # degrees(atan2f(-wind.y, -wind.x)) = -53.13.
    assert m.direction == pytest.approx(-math.degrees(math.atan2(4.0, 3.0)), abs=0.05)
    assert m.direction % 360.0 == pytest.approx(306.87, abs=0.05)


def test_wind_cov_is_px4s_form_of_the_same_estimate():
    backend = make_backend("mock", initial(wind_ne=(-3.0, 4.0)))
    s = run(backend, 5.0)
    m = roundtrip(px4_streams.wind_cov(snap(state=s, sim_s=5.0)))
    # WIND_COV.hpp: wind_x/wind_y the north/east velocity of the air (where it blows TO)
    assert (m.wind_x, m.wind_y) == pytest.approx((-3.0, 4.0), abs=1e-3)
    assert m.time_usec == 5_000_000 and m.wind_alt == pytest.approx(s.alt_m, abs=1e-3)


def _streamed(v, seconds: float) -> dict[str, list]:
    """The messages a vehicle streams to a ground station over ``seconds`` of its clock."""
    station = RawStation(port_of(v))
    try:
        station.hello()
        got: dict[str, list] = {}
        start = v.sim_s

        def collect(m):
            got.setdefault(m.get_type(), []).append(m)
            return v.sim_s - start >= seconds

        station.wait_for(collect, timeout_s=seconds / v.clock.time_scale + 10.0)
        return got
    finally:
        station.close()


@pytest.mark.integration
def test_arduplane_streams_its_wind_estimate_at_the_extra3_default_and_px4_wind_cov():
    wind_ne = (-3.0, 4.0)
    ap = start_vehicle(initial=make_initial(wind_ne=wind_ne), time_scale=4.0)
    px4 = Px4Endpoint(
        make_backend("mock", make_initial(wind_ne=wind_ne)), system_id=7, urls=["udpin:127.0.0.1:0"],
        home=(ORIGIN.lat_deg, ORIGIN.lon_deg, ORIGIN.alt_m), time_scale=4.0,
    ).start()  # fmt: skip
    try:
        ap_got, px4_got = _streamed(ap, 12.0), _streamed(px4, 12.0)
    finally:
        ap.stop()
        px4.stop()
    # ArduPlane: WIND in SRn_EXTRA3 at 1 Hz by default (no request needed), speed and FROM direction
    assert 10 <= len(ap_got["WIND"]) <= 14, len(ap_got["WIND"])
    assert all(w.speed == pytest.approx(5.0, abs=0.2) for w in ap_got["WIND"][2:])
    assert ap_got["WIND"][-1].direction == pytest.approx(-53.13, abs=2.0)
    assert ap.params["SR0_EXTRA3"] == 1.0 and "WIND_COV" not in ap_got
    # PX4: no WIND (an ArduPilot message), WIND_COV at 0.5 Hz (Normal link mode)
    assert "WIND" not in px4_got
    assert 5 <= len(px4_got["WIND_COV"]) <= 8, len(px4_got["WIND_COV"])
    assert (px4_got["WIND_COV"][-1].wind_x, px4_got["WIND_COV"][-1].wind_y) == pytest.approx(wind_ne, abs=0.2)


def test_mock_turbulence_is_seeded_and_has_the_milspec_intensity():
    base = initial(wind_ne=(0.0, 0.0))

    def gusts(seed):
        b = make_backend("mock", dataclasses.replace(base, turbulence="moderate", turbulence_seed=seed, vehicle_id=2))
        out = []
        for _ in range(20000):  # 1000 s at 20 Hz
            b.step(0.05)
            s = b.state()
            out.append(
                (s.vn_mps - s.airspeed_mps * math.cos(s.yaw_rad), s.ve_mps - s.airspeed_mps * math.sin(s.yaw_rad))
            )
        return np.array(out)

    a, b, c = gusts(5), gusts(5), gusts(6)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    sigma, _ = dryden_parameters("moderate", base.alt_m - base.origin_alt_m)
    # ~75 correlation times: the sample std is within ~20% of the model's.
    assert np.std(a, axis=0) == pytest.approx([sigma, sigma], rel=0.25)
