import math

import pytest

pytest.importorskip("jsbsim")

from vehicles.backend import InitialState  # noqa: E402

G = 9.80665
ORIGIN_ALT_M = 488.0


def initial(**over) -> InitialState:
    """A c172x at 100 m above the origin, 33 m/s TAS, heading north, damaged right aileron."""
    base = dict(
        lat_deg=47.397742,
        lon_deg=8.545594,
        alt_m=ORIGIN_ALT_M + 100.0,
        origin_alt_m=ORIGIN_ALT_M,
        yaw_rad=0.0,
        airspeed_mps=33.0,
        bank_left_limit_rad=math.radians(35.0),
        bank_right_limit_rad=math.radians(12.0),
    )
    base.update(over)
    return InitialState(**base)


def fly(backend, seconds: float, dt_s: float = 0.05):
    """Step ``backend`` for ``seconds`` of simulated time; return the states, one per ``dt_s``."""
    out = []
    for _ in range(int(round(seconds / dt_s))):
        backend.step(dt_s)
        out.append(backend.state())
    return out
