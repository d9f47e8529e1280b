"""What the engines share in wind: the initial ground state, the gust noise keys, the settle
window, the gust jump, and the per-vehicle statistics of the window (docs/guides/wind.md).

The engines integrate the *ground* state ``(x, y, chi, V_g)`` (course and ground speed): in a
wind that is steady over a step the ground-frame rates are exact (mission.guidance.wind). Gusts
change the wind every ``gust_every`` steps; the air velocity is continuous across the change,
so the ground velocity jumps by the change in wind (:func:`gust_jump`).
"""

from collections import namedtuple

import numpy as np

from mission.sim.problem import BatchProblem
from vehicles.turbulence import gust_initial, gust_normals, stream_keys

# Settle-window statistics (N,) filled by the engines, one sample per step inside the window.
WIND_BOOKS = (
    "d_min d_max e2_sum n_samples sweep lap_sum lap_rate lap_n lap_k lap_dev lap_rate_dev "
    "va_min va_max bank_peak airspeed_sat_s"
)
WindBooks = namedtuple("WindBooks", WIND_BOOKS)
# Fixed per-vehicle inputs of the window: its start time, the lap period, expected radius, rate.
Window = namedtuple("Window", "start lap radius rate")


def new_books(n: int) -> WindBooks:
    inf = np.full(n, np.inf)
    z = np.zeros(n)
    return WindBooks(inf, -inf, z, z.copy(), z.copy(), z.copy(), z.copy(), z.copy(), z.copy(),
                     np.full(n, -1.0), np.full(n, -1.0), inf.copy(), -inf.copy(), z.copy(), z.copy())  # fmt: skip


def settle_window(p: BatchProblem, duration_s: float) -> Window:
    """The last two orbit periods of each vehicle's root leader, or the last 10% if longer."""
    rate = np.abs(p.rate_expected)
    lap = np.where(np.isfinite(rate) & (rate > 0), 2.0 * np.pi / np.where(rate > 0, rate, 1.0), duration_s)
    length = np.minimum(np.maximum(2.0 * lap, 0.1 * duration_s), duration_s)
    return Window(duration_s - length, np.minimum(lap, length), p.radius_expected, p.rate_expected)


def gust_every(p: BatchProblem, dt_s: float) -> int:
    """Steps between gust updates (0: no turbulence in this batch)."""
    if not p.wind.turbulent:
        return 0
    return max(1, int(round(p.wind.gust_dt_s / dt_s)))


def gust_keys(p: BatchProblem) -> np.ndarray:
    """(N,) uint64: each vehicle's gust noise stream, from its scenario seed and its id only
    (vehicles.turbulence.gust_normals: counter-based, so no stream is stepped on the host)."""
    return stream_keys(p.wind.seed, p.ids)


def update_normals(keys: np.ndarray, update: int) -> np.ndarray:
    """(N, 3) standard normals of gust update ``update`` (0: the initial state) of every stream."""
    return np.stack(gust_normals(keys, np.full(keys.shape, update, dtype=np.uint64)), axis=1)


def initial_gusts(p: BatchProblem, keys: np.ndarray) -> np.ndarray:
    """(N, 3) stationary gust states at t = 0 (zeros where a vehicle has no turbulence)."""
    return gust_initial(p.wind.gust, update_normals(keys, 0))


def initial_ground_state(p: BatchProblem, gust_state: np.ndarray):
    """``(x, y, chi, V_g, gust_x, gust_y)`` at t = 0.

    Ground mode starts on the scenario's course at its ground speed (the hold has settled); air
    mode starts on the scenario's air heading at its airspeed, so the wind adds to it.
    """
    w = p.wind
    ug, vg = gust_state[:, 0], w.gust[:, 9] * gust_state[:, 1] + w.gust[:, 10] * gust_state[:, 2]
    c, s = np.cos(p.gamma0), np.sin(p.gamma0)
    gx, gy = ug * c - vg * s, ug * s + vg * c  # the air heading is gamma0 (ground mode: near it)
    air = w.mode  # 1.0 for air mode
    vx = p.speed * c + air * (w.wind_x + gx)
    vy = p.speed * s + air * (w.wind_y + gy)
    return p.x0.copy(), p.y0.copy(), np.arctan2(vy, vx), np.hypot(vx, vy), gx, gy


def gust_jump(vg, cos_chi, sin_chi, dwx, dwy):
    """Ground velocity after the wind changes by ``(dwx, dwy)``: ``(V_g, cos chi, sin chi, d chi)``.

    Elementwise (numba compiles it for the kernel). The course change is an atan2 of the new
    velocity in the old course frame, so ``chi`` stays continuous (unwrapped).
    """
    vx = vg * cos_chi + dwx
    vy = vg * sin_chi + dwy
    speed = np.sqrt(vx * vx + vy * vy)
    dchi = np.arctan2(cos_chi * vy - sin_chi * vx, cos_chi * vx + sin_chi * vy)
    inv = 1.0 / np.maximum(speed, 1e-9)
    return speed, vx * inv, vy * inv, dchi


def air_heading_gust(ug, vg, vgs, cos_chi, sin_chi, wind_x, wind_y):
    """Gust (east, north) of body-axis gusts ``(ug, vg)`` for an aircraft at ground velocity
    ``vgs a(chi)`` in the wind ``(wind_x, wind_y)`` (its air heading from the air velocity)."""
    ax = vgs * cos_chi - wind_x
    ay = vgs * sin_chi - wind_y
    inv = 1.0 / np.maximum(np.sqrt(ax * ax + ay * ay), 1e-9)
    c, s = ax * inv, ay * inv
    return ug * c - vg * s, ug * s + vg * c
