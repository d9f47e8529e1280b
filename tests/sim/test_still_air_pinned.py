"""A scenario without [wind] flies exactly as before wind existed: bit for bit.

The digest was taken from the numba engine on config/case1.toml before the wind code went in
(commit 805a9d0). If a change to the still-air path is intended, re-pin it deliberately.

The numpy engine is held to the pinned numba trajectory instead of to a digest of its own:
numpy picks its sin/cos/arctan2 kernels by CPU at run time (on AVX-512 machines it uses SVML),
so its last bits differ from machine to machine while numba's compiled scalar maths do not.
The two engines run the same equations, so they agree to ~1e-11 m after 20 s; the tolerance
below is two orders of magnitude above that and far below any behavioural change.
"""

import hashlib

import numpy as np

from mission.plan import build_plan
from mission.scenario import load_scenario
from mission.sim.numba_engine import integrate_numba
from mission.sim.numpy_engine import integrate_numpy
from mission.sim.problem import problem_from_plans
from tests.conftest import CONFIG

PINNED_NUMBA = "18d0d0295b33329d9f10dbc7e2297a0a7c116951fac5f5570694c7b81b0f96f4"
FIELDS = (
    "x",
    "y",
    "gamma",
    "turn_rate",
    "radius",
    "last_out_s",
    "saturated_s",
    "trace_x",
    "trace_y",
    "trace_u",
)


def _digest(result) -> str:
    h = hashlib.sha256()
    for name in FIELDS:
        h.update(np.ascontiguousarray(getattr(result, name), dtype=np.float64).tobytes())
    return h.hexdigest()


def _case1():
    plan = build_plan(load_scenario(CONFIG / "case1.toml"))
    assert plan.scenario.wind is None
    return problem_from_plans([plan])


def test_case1_without_wind_is_bit_identical_to_before():
    result = integrate_numba(_case1(), 20.0, 0.01, trace_every=100)
    assert _digest(result) == PINNED_NUMBA


def test_numpy_engine_without_wind_follows_the_pinned_trajectory():
    reference = integrate_numba(_case1(), 20.0, 0.01, trace_every=100)
    assert _digest(reference) == PINNED_NUMBA
    result = integrate_numpy(_case1(), 20.0, 0.01, trace_every=100)
    for name in FIELDS:
        got = np.asarray(getattr(result, name), dtype=np.float64)
        want = np.asarray(getattr(reference, name), dtype=np.float64)
        np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-9, err_msg=name)
