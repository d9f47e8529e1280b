"""The scenario's [wind] turbulence on the JSBSim backend (docs/guides/jsbsim.md#wind-and-turbulence).

The backend feeds the stack's MIL-F-8785C Dryden gusts to JSBSim (sim_bridge.gusts): JSBSim's own
milspec model takes the altitude above sea level and, ~1930 ft ASL here, gives twice the
low-altitude intensity. The null test still settles FGWinds' turb-type enum: with the milspec
properties set, types 0 and 1 give no gusts at all, 3 (ttMilspec) and 4 (ttTustin) both do.
"""

import math

import numpy as np
import pytest

from sim_bridge.backend import JSBSIM_MILSPEC, JSBSimBackend
from sim_bridge.gusts import VERTICAL_STREAM, ScenarioGusts, vertical_parameters
from tests.sim.gust_streams import gust_streams, update_normals
from tests.sim_bridge.conftest import ORIGIN_ALT_M, fly, initial
from vehicles.turbulence import GUST_DT_S, DrydenGust, dryden_parameters, gust_coefficients, stream_keys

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


def _ned_series(gusts: ScenarioGusts, seconds: float, yaw_rad: float = 0.3) -> np.ndarray:
    out = []
    for _ in range(int(round(seconds / GUST_DT_S))):
        gusts.advance(GUST_DT_S)
        out.append(gusts.ned(yaw_rad))
    return np.array(out)


@pytest.mark.parametrize("level", ["light", "moderate", "severe"])
def test_scenario_gusts_have_the_low_altitude_milspec_intensities(level):
    sigma_h, _ = dryden_parameters(level, 100.0)
    sigma_w, _ = vertical_parameters(level, 100.0)
    std = np.std(_ned_series(ScenarioGusts(level, 100.0, 33.0, seed=4, vehicle_id=2), 4000.0), axis=0)
    assert np.all(np.abs(std[:2] / sigma_h - 1.0) < 0.1), std
    assert abs(std[2] / sigma_w - 1.0) < 0.1, std


def test_horizontal_gusts_are_the_mocks_for_the_same_seed():
    """The JSBSim aircraft meets the gusts the mock vehicle and the batch engines fly."""
    yaw = 1.1
    ned = _ned_series(ScenarioGusts("moderate", 120.0, 30.0, seed=7, vehicle_id=3), 5.0, yaw)
    mock = DrydenGust("moderate", 120.0, 30.0, 7, 3)
    mock.step()  # ScenarioGusts draws its first sample at construction, as the mock vehicle does
    uv = np.array([mock.step() for _ in range(len(ned))])
    s, c = math.sin(yaw), math.cos(yaw)
    assert np.allclose(ned[:, 0], uv[:, 0] * c + uv[:, 1] * s)
    assert np.allclose(ned[:, 1], uv[:, 0] * s - uv[:, 1] * c)


def _vertical_streams(level, airspeed, seed, ids, n_steps):
    """The vertical gusts of vehicles ``ids`` of scenario ``seed``, as arrays: the lateral Dryden
    form with (sigma_w, L_w), driven by the counter-based normals of the vertical channel."""
    coef = gust_coefficients(*vertical_parameters(level, 100.0), airspeed, GUST_DT_S)
    keys = stream_keys(np.full(len(ids), seed), ids, VERTICAL_STREAM)
    return gust_streams(coef, keys, n_steps)[:, 1, :]


def test_the_vertical_gust_is_the_counter_based_stream_of_its_own_channel():
    """Bit for bit the arrays' stream on the vertical key: the one generator, not a second."""
    down = _ned_series(ScenarioGusts("moderate", 100.0, 30.0, seed=5, vehicle_id=4), 20.0)[:, 2]
    # ScenarioGusts makes update 1 at construction (as the mock does): its series starts at update 2.
    assert np.array_equal(down, _vertical_streams("moderate", 30.0, 5, np.array([4]), len(down) + 1)[1:, 0])


@pytest.mark.parametrize("level", ["light", "moderate", "severe"])
def test_vertical_gust_has_the_milspec_sigma_w_and_l_w_within_ten_percent(level):
    airspeed = 33.0
    sigma_w, scale_w = vertical_parameters(level, 100.0)
    w = _vertical_streams(level, airspeed, 4, np.arange(1, 41), 6000)  # 1-2% off in trials
    assert w.std() == pytest.approx(sigma_w, rel=0.10)
    lag = int(round(scale_w / (airspeed * GUST_DT_S)))  # frozen field: lag k is k dt V metres
    xi = lag * GUST_DT_S * airspeed
    rho = float(np.mean(w[:-lag] * w[lag:]) / np.mean(w * w))
    lo, hi = 0.3 * scale_w, 3.0 * scale_w  # rho = exp(-xi / L)(1 - xi / 2L), increasing in L
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if math.exp(-xi / mid) * (1 - xi / (2 * mid)) < rho else (lo, mid)
    assert 0.5 * (lo + hi) == pytest.approx(scale_w, rel=0.10)


def test_vertical_gust_is_seeded_and_repeatable():
    def down(seed, vehicle_id):
        return _ned_series(ScenarioGusts("light", 100.0, 33.0, seed, vehicle_id), 10.0)[:, 2].tolist()

    assert down(3, 2) == down(3, 2)
    assert down(3, 2) != down(4, 2) and down(3, 2) != down(3, 1)


def test_vertical_noise_is_independent_of_the_horizontal_stream():
    n = 200_000
    seeds, ids = np.arange(n) // 7, np.arange(n) % 7 + 1
    horizontal = update_normals(stream_keys(seeds, ids), 5)
    vertical = update_normals(stream_keys(seeds, ids, VERTICAL_STREAM), 5)
    for h in horizontal:
        for v in vertical:
            assert abs(np.corrcoef(h, v)[0, 1]) < 5 / math.sqrt(n)
    for v in vertical:
        assert abs(v.mean()) < 5 / math.sqrt(n) and v.std() == pytest.approx(1.0, abs=0.01)
    # And in the gusts themselves: one aircraft's down gust against its north and east ones.
    ned = _ned_series(ScenarioGusts("moderate", 100.0, 33.0, seed=4, vehicle_id=2), 4000.0)
    n_independent = len(ned) * GUST_DT_S * 33.0 / (2 * 100.0)  # ~one sample per two scale lengths
    for axis in (0, 1):
        assert abs(np.corrcoef(ned[:, axis], ned[:, 2])[0, 1]) < 4 / math.sqrt(n_independent)


def test_no_turbulence_gives_no_gusts():
    assert np.all(_ned_series(ScenarioGusts("none", 100.0, 33.0, 1, 1), 5.0) == 0.0)


@pytest.mark.slow
def test_jsbsim_total_wind_has_the_milspec_intensity_at_the_aircrafts_height():
    """A null-style run (no steady wind): JSBSim's own total wind, read back, carries the
    MIL-F-8785C low-altitude sigmas for light turbulence 100 m above the origin (~6 s)."""
    b = JSBSimBackend(initial(turbulence="light", turbulence_seed=2, vehicle_id=3))
    names = ("atmosphere/total-wind-north-fps", "atmosphere/total-wind-east-fps", "atmosphere/total-wind-down-fps")
    wind = []
    for _ in range(6000):
        b.step(0.05)
        wind.append([b._fdm[n] * FT for n in names])
    std = np.std(np.array(wind), axis=0)
    sigma_h, _ = dryden_parameters("light", 100.0)
    sigma_w, _ = vertical_parameters("light", 100.0)
    assert abs(math.sqrt(np.mean(std[:2] ** 2)) / sigma_h - 1.0) < 0.15, std
    assert np.all(np.abs(std[:2] / sigma_h - 1.0) < 0.25), std
    assert abs(std[2] / sigma_w - 1.0) < 0.15, std
