"""The mock vehicle in the scenario's wind: steady wind, the same Dryden turbulence as the batch
simulator, and the WIND (168) message an autopilot's own estimator would send."""

import dataclasses
import math

import numpy as np
import pytest

from mission.scenario import load_scenario
from tests.conftest import CONFIG
from tests.vehicles.test_endpoint_parts import roundtrip, snap
from tests.vehicles.test_mock_and_factory import initial, run
from vehicles.endpoint import telemetry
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
    assert m.speed == pytest.approx(5.0, abs=1e-3)
    # ...so it comes FROM the north-west: 360 - atan(4/3) = 306.87 deg.
    assert m.direction == pytest.approx(360.0 - math.degrees(math.atan2(4.0, 3.0)), abs=0.05)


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
