"""A scenario without [wind] flies exactly as before wind existed: bit for bit.

The digests were taken from both engines on config/case1.toml before the wind code went in
(commit 805a9d0). If a change to the still-air path is intended, re-pin them deliberately.
"""

import hashlib

import numpy as np
import pytest

from mission.plan import build_plan
from mission.scenario import load_scenario
from mission.sim.numba_engine import integrate_numba
from mission.sim.numpy_engine import integrate_numpy
from mission.sim.problem import problem_from_plans
from tests.conftest import CONFIG

PINNED = {
    "numpy": "220eee6ff9f9b2651a49210611956c894fffea12e074efc6be089dc4614e1c1e",
    "numba": "18d0d0295b33329d9f10dbc7e2297a0a7c116951fac5f5570694c7b81b0f96f4",
}


def _digest(result) -> str:
    h = hashlib.sha256()
    for a in (
        result.x,
        result.y,
        result.gamma,
        result.turn_rate,
        result.radius,
        result.last_out_s,
        result.saturated_s,
        result.trace_x,
        result.trace_y,
        result.trace_u,
    ):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


@pytest.mark.parametrize("engine", ["numpy", "numba"])
def test_case1_without_wind_is_bit_identical_to_before(engine):
    plan = build_plan(load_scenario(CONFIG / "case1.toml"))
    assert plan.scenario.wind is None
    integrate = integrate_numpy if engine == "numpy" else integrate_numba
    result = integrate(problem_from_plans([plan]), 20.0, 0.01, trace_every=100)
    assert _digest(result) == PINNED[engine]
