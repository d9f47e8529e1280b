"""The wind study's chain, reproduced: a leader on an *exact* ground circle at constant airspeed,
three followers behind it, and the follower law fed three ways in a steady wind.

- ``"air"``: the paper's law on air data (own and the neighbour's air heading), ``u`` a heading rate;
- ``"heading-rate"``: course over ground in, ``u`` applied as a heading rate (the stack's agent
  before the ground-frame law; what ``wind_mode = "air"`` flies);
- ``"course-rate"``: course in, ``u`` flown as a course rate at constant airspeed (the bank
  ``V_g u / cos(crab)``), no ground-speed hold.

The ground-frame law (course rate *and* ground-speed hold) is the batch simulator's ground mode
and needs no separate model: there the chain is exact. Pure numpy; RK4 on all runs at once.
"""

import numpy as np

from mission.guidance.follower import follower_demand
from mission.guidance.wind import wind_vector_enu

LAWS = ("air", "heading-rate", "course-rate")


def _leader(theta, radius, airspeed, wx, wy):
    """Position, air heading, course and ground speed of a leader on the CCW ground circle."""
    tx, ty = -np.sin(theta), np.cos(theta)
    along = wx * tx + wy * ty
    across = -wx * ty + wy * tx  # wind component along the outward normal (cos, sin) is -across
    vg = along + np.sqrt(airspeed**2 - across**2)
    psi = np.arctan2(vg * ty - wy, vg * tx - wx)
    return radius * np.cos(theta), radius * np.sin(theta), psi, theta + 0.5 * np.pi, vg


def chain_band(ratios, laws=LAWS, gains=(1.0, 1.0), speeds=(22.0, 18.0, 25.0), airspeed=20.0, radius=200.0,
               duration_s=1200.0, settle_s=900.0, dt_s=0.02, from_deg=225.0):  # fmt: skip
    """``{(law, ratio): [(min, max) of ground distance / expected radius per follower]}``.

    Expected radius ``v_i / omega`` with ``omega = V / R`` (as the plan expects it); the band is taken over ``t >= settle_s``. ``None`` for a follower that stopped circling
    the target (its winding over the settle window is under 0.9 per leader lap).
    """
    runs = [(law, r) for law in laws for r in ratios]
    m = len(runs)
    mode = np.array([laws.index(law) for law, _ in runs], dtype=float)[:, None]
    wx, wy = (np.array(c)[:, None] for c in wind_vector_enu(np.array([r for _, r in runs]) * airspeed, from_deg))
    v = np.broadcast_to(np.asarray(speeds, dtype=float), (m, len(speeds)))
    c1, c2 = gains
    # Followers start behind one another on circles of their expected radius, on course.
    ang = -0.6 * np.arange(1, len(speeds) + 1)[None, :] + np.zeros((m, 1))
    rad = v * radius / airspeed
    state = [rad * np.cos(ang), rad * np.sin(ang), ang + 0.5 * np.pi, np.zeros((m, 1))]  # x, y, psi, theta

    def rates(x, y, psi, theta):
        lx, ly, lpsi, lchi, lvg = _leader(theta, radius, airspeed, wx, wy)
        gvx, gvy = v * np.cos(psi) + wx, v * np.sin(psi) + wy
        chi, vg = np.arctan2(gvy, gvx), np.hypot(gvx, gvy)
        nx, ny = np.concatenate([lx, x[:, :-1]], 1), np.concatenate([ly, y[:, :-1]], 1)
        own = np.where(mode == 0, psi, chi)
        nbr = np.where(mode == 0, np.concatenate([lpsi, psi[:, :-1]], 1), np.concatenate([lchi, chi[:, :-1]], 1))
        u = follower_demand(own, nbr, np.arctan2(ny - y, nx - x), c1, c2)
        cos_crab = np.maximum(np.cos(psi - chi), 0.2)
        dpsi = np.where(mode == 2, vg * u / (v * cos_crab), u)
        return gvx, gvy, dpsi, lvg / radius

    n = int(round(duration_s / dt_s))
    lo = np.full((m, len(speeds)), np.inf)
    hi = -lo
    sweep = np.zeros((m, len(speeds)))
    lap_time = np.zeros((m, 1))
    for k in range(n + 1):
        t = k * dt_s
        if t >= settle_s:
            d = np.hypot(state[0], state[1])
            lo, hi = np.minimum(lo, d), np.maximum(hi, d)
            k1 = rates(*state)
            sweep += dt_s * (state[0] * k1[1] - state[1] * k1[0]) / d**2
            lap_time += dt_s * k1[3] / (2 * np.pi)
        if k == n:
            break
        k1 = rates(*state)
        k2 = rates(*(s + 0.5 * dt_s * q for s, q in zip(state, k1)))
        k3 = rates(*(s + 0.5 * dt_s * q for s, q in zip(state, k2)))
        k4 = rates(*(s + dt_s * q for s, q in zip(state, k3)))
        state = [s + dt_s / 6 * (a + 2 * b + 2 * c + e) for s, a, b, c, e in zip(state, k1, k2, k3, k4)]
    expected = v * radius / airspeed  # the stack's radius_expected: v_i / omega_root, omega_root = V / R
    circles = sweep / (2 * np.pi) >= 0.9 * lap_time
    out = {}
    for q, key in enumerate(runs):
        out[key] = [
            (float(lo[q, i] / expected[q, i]), float(hi[q, i] / expected[q, i])) if circles[q, i] else None
            for i in range(len(speeds))
        ]
    return out
