"""JSBSim's own milspec turbulence behind the scenario's [wind] turbulence (docs/guides/wind.md).

The null test settles FGWinds' turb-type enum: with the milspec properties set, types 0 and 1
give no gusts at all, 3 (ttMilspec) and 4 (ttTustin) both give Dryden gusts of the level's size.
"""

import math

import numpy as np
import pytest

from sim_bridge.backend import JSBSIM_MILSPEC, JSBSimBackend
from tests.sim_bridge.conftest import ORIGIN_ALT_M, fly, initial
from vehicles.turbulence import dryden_parameters

FT = 0.3048


def _gust_std(turb_type: int, seconds: float = 60.0) -> np.ndarray:
    import jsbsim

    f = jsbsim.FGFDMExec(None)
    f.set_debug_level(0)
    f.load_model("c172x")
    f["ic/h-sl-ft"], f["ic/vc-kts"] = 1000.0, 90.0
    f.run_ic()
    f["atmosphere/turb-type"] = turb_type
    f["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = 50.0
    f["atmosphere/turbulence/milspec/severity"] = 4
    out = []
    for _ in range(int(seconds * 120)):
        f.run()
        out.append((f["atmosphere/total-wind-north-fps"], f["atmosphere/total-wind-east-fps"]))
    return np.std(np.array(out) * FT, axis=0)


@pytest.mark.slow
def test_null_test_settles_the_turb_type_enum(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the c172x writes a CSV log into the working directory
    assert np.all(_gust_std(0, 20.0) == 0.0) and np.all(_gust_std(1, 20.0) == 0.0)
    milspec = _gust_std(JSBSIM_MILSPEC)
    assert JSBSIM_MILSPEC == 3
    assert np.all(milspec > 0.5) and np.all(milspec < 4.0)  # moderate at 1000 ft: sigma 1.5 m/s
    assert np.all(_gust_std(4) > 0.5)  # Tustin: the same spectrum, another discretisation


@pytest.mark.slow
def test_backend_flies_the_scenario_turbulence_and_holds_altitude_in_light():
    b = JSBSimBackend(initial(turbulence="light", turbulence_seed=2, vehicle_id=3))
    states = fly(b, 60.0)
    gust = [(s.vn_mps - s.airspeed_mps * math.cos(s.yaw_rad), s.ve_mps - s.airspeed_mps * math.sin(s.yaw_rad))
            for s in states]  # fmt: skip
    sigma, _ = dryden_parameters("light", 100.0)
    assert 0.2 * sigma < float(np.max(np.std(gust, axis=0))) < 3.0 * sigma
    alts = [abs(s.alt_m - (ORIGIN_ALT_M + 100.0)) for s in states]
    assert max(alts) < 10.0  # the inner loops hold altitude in light turbulence


@pytest.mark.slow
def test_jsbsim_gusts_are_seeded_by_scenario_seed_and_id():
    def tail(seed):
        states = fly(JSBSimBackend(initial(turbulence="light", turbulence_seed=seed, vehicle_id=3)), 10.0)
        return [s.vn_mps for s in states[-5:]]

    assert tail(2) == tail(2) and tail(2) != tail(5)
