"""The scenario's turbulence for the JSBSim backend: the stack's own MIL-F-8785C Dryden gusts,
fed to JSBSim as ``atmosphere/gust-{north,east,down}-fps``. Pure numpy, no JSBSim here.

Why not JSBSim's own milspec model (``atmosphere/turb-type`` 3): FGWinds::Turbulence is called
with the altitude *above sea level* (``Turbulence(in.AltitudeASL)``, src/models/atmosphere/
FGWinds.cpp), and only below 1000 ft does it use the low-altitude (W20) intensities; from 1000
to 2000 ft it blends into, and above 2000 ft it is, the medium/high-altitude probability-of-
exceedance table (MIL-F-8785C Fig. 7), with ``sigma_u = sigma_w``. The stack flies ~100 m above
an origin at 488 m, i.e. ~1930 ft ASL: JSBSim's "light" there is ``sigma = 2.5 + 0.93 (6.9 -
2.5)`` fps = 2.0 m/s on every axis (measured 1.1 / 2.0 / 2.0 m/s N/E/D), twice the low-altitude
figure for 100 m above the ground (1.05 m/s horizontal, 0.76 m/s vertical). No severity index
or W20 fixes that: above 1000 ft ASL the three axes have one sigma, and the table's rows jump
by ~60% per step. So the gusts come from :mod:`vehicles.turbulence`, with the height above the
origin, and the horizontal ones are the very gusts the mock and the batch engines fly for the
same seed and vehicle (docs/guides/jsbsim.md#wind-and-turbulence).
"""

from __future__ import annotations

import math

from vehicles.turbulence import FT, GUST_DT_S, W20_FPS, DrydenGust

# The vertical gust's noise channel (vehicles.turbulence.stream_keys): the same counter-based
# generator as the horizontal gusts on a stream of its own, so the horizontal ones stay the mock's.
VERTICAL_STREAM = 1


def vertical_parameters(level: str, height_m: float) -> tuple[float, float]:
    """``(sigma_w, L_w)`` (m/s, m): MIL-F-8785C low altitude, ``sigma_w = 0.1 W20``, ``L_w = h``."""
    h_ft = min(max(height_m / FT, 10.0), 1000.0)
    return 0.1 * W20_FPS[level] * FT, h_ft * FT


class ScenarioGusts:
    """One aircraft's gusts (m/s, NED), updated every GUST_DT_S of simulated time."""

    def __init__(self, level: str, height_m: float, airspeed_mps: float, seed: int, vehicle_id: int):
        self._horizontal = DrydenGust(level, height_m, airspeed_mps, seed, vehicle_id)
        # The vertical Dryden form is the lateral one with L_w: the lateral output of a gust made
        # with (sigma_w, L_w) on the vertical channel.
        self._vertical = DrydenGust(
            level,
            height_m,
            airspeed_mps,
            seed,
            vehicle_id,
            channel=VERTICAL_STREAM,
            parameters=vertical_parameters(level, height_m),
        )
        self._uv = self._horizontal.step()
        self._w = self._vertical.step()[1]
        self._clock = 0.0

    def advance(self, dt_s: float) -> None:
        self._clock += dt_s
        while self._clock >= GUST_DT_S - 1e-12:
            self._clock -= GUST_DT_S
            self._uv = self._horizontal.step()
            self._w = self._vertical.step()[1]

    def ned(self, yaw_rad: float) -> tuple[float, float, float]:
        """The gust now, north / east / down; ``u`` along and ``v`` left of the air heading."""
        ug, vg = self._uv
        s, c = math.sin(yaw_rad), math.cos(yaw_rad)
        return ug * c + vg * s, ug * s - vg * c, self._w
