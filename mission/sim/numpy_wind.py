"""Reference integrator in wind: RK4 on the ground state ``(x, y, chi, V_g)``, in numpy.

The same guidance seam as in still air (:func:`mission.guidance.demand.turn_demand`, on the
course and, in ground mode, the ground speed), then the wind controls
(:func:`mission.guidance.demand.wind_step`: airspeed rate, lateral acceleration and the exact
ground-frame rates). The wind is constant over a step; gusts change it every few steps
(mission.sim.wind_setup), with the counter-based noise of vehicles.turbulence; each gust's swing
of the course adds to the course error ``ce`` the course hold flies out, held over a step and
forgotten between steps. The kernels (mission.sim.numba_wind, mission.sim.lanes_wind) must agree
with this.
"""

import numpy as np

from mission.guidance.angles import saturate
from mission.guidance.demand import wind_step
from mission.guidance.leader import leader_next_phase_unit
from mission.guidance.wind import course_error_decay
from mission.sim.numpy_engine import BAND, _Roles, demands
from mission.sim.problem import BatchProblem
from mission.sim.result import BatchResult
from mission.sim.wind_setup import (
    WindBooks,
    air_heading_gust,
    gust_every,
    gust_jump,
    gust_keys,
    initial_ground_state,
    initial_gusts,
    new_books,
    settle_window,
    update_normals,
)
from vehicles.limits import G_MPS2
from vehicles.turbulence import gust_output, gust_step


def _law_speed(p, vg):
    """The speed the leader's law feeds forward: its scenario speed in both modes (in ground mode
    wind_step flies the law's course rate ``u`` as ``u V_g / v``, the law's path at the ground
    speed the hold gets: feeding ``V_g`` here as well would count it twice)."""
    return p.speed


def _evaluate(p, roles, phase, x, y, chi, c, s, vg, wx, wy, ce):
    """Everything at one state: demand, command, airspeed, crab, controls, and the rates."""
    dem = demands(p, phase, x, y, chi, c, s, roles, law_speed=_law_speed(p, vg))
    u = saturate(dem, p.u_min, p.u_max)
    w = p.wind
    dchi, dvg, va, lat, clip = wind_step(
        w.mode, p.speed, vg, u, ce, c, s, wx, wy, w.va_min, w.va_max, w.lat_min, w.lat_max
    )
    return dem, u, va, lat, clip, (vg * c, vg * s, dchi, dvg)


def _sample_books(b: WindBooks, win, t, dt, x, y, vx, vy, u, va, lat, tx, ty):
    """One sample of the settle-window statistics (the kernel has the same, per vehicle)."""
    m = t >= win.start
    if not np.any(m):
        return
    dx, dy = x - tx, y - ty
    d = np.sqrt(dx * dx + dy * dy)
    rel = d / win.radius - 1.0
    np.minimum(b.d_min, np.where(m, d, np.inf), out=b.d_min)
    np.maximum(b.d_max, np.where(m, d, -np.inf), out=b.d_max)
    b.e2_sum[m] += rel[m] ** 2
    b.n_samples[m] += 1.0
    b.sweep[m] += (dt * (dx * vy - dy * vx) / np.maximum(d * d, 1e-12))[m]
    k_lap = np.floor((t - win.start) / win.lap)
    close = m & (k_lap != b.lap_k) & (b.lap_n > 0)
    if np.any(close):
        dev = np.abs(b.lap_sum / np.maximum(b.lap_n, 1.0) / win.radius - 1.0)
        rdev = np.abs(b.lap_rate / np.maximum(b.lap_n, 1.0) - win.rate) / np.abs(win.rate)
        b.lap_dev[close] = np.maximum(b.lap_dev, dev)[close]
        b.lap_rate_dev[close] = np.maximum(b.lap_rate_dev, rdev)[close]
        for arr in (b.lap_sum, b.lap_rate, b.lap_n):
            arr[close] = 0.0
    b.lap_k[m] = k_lap[m]
    b.lap_sum[m] += d[m]
    b.lap_rate[m] += u[m]
    b.lap_n[m] += 1.0
    np.minimum(b.va_min, np.where(m, va, np.inf), out=b.va_min)
    np.maximum(b.va_max, np.where(m, va, -np.inf), out=b.va_max)
    np.maximum(b.bank_peak, np.where(m, np.abs(lat) / G_MPS2, 0.0), out=b.bank_peak)


def integrate_numpy_wind(p: BatchProblem, duration_s, dt_s, trace_every=0, progress=None) -> BatchResult:
    w = p.wind
    n_steps = int(round(duration_s / dt_s))
    every = gust_every(p, dt_s)
    keys = gust_keys(p)
    gust = initial_gusts(p, keys)
    x, y, chi, vg, gx, gy = initial_ground_state(p, gust)
    c, s = np.cos(chi), np.sin(chi)
    ce, decay = np.zeros(p.n), course_error_decay(dt_s)
    phase, last_out, sat = p.initial_phase(), np.full(p.n, -1.0), np.zeros(p.n)
    books, win = new_books(p.n), settle_window(p, duration_s)
    roles = _Roles(p)
    traces = _traces(p.n, n_steps, trace_every)
    for k in range(n_steps + 1):
        t = k * dt_s
        if every and k > 0 and k % every == 0:
            n = update_normals(keys, k // every)
            g = gust_step(gust[:, 0], gust[:, 1], gust[:, 2], n[:, 0], n[:, 1], n[:, 2], *w.gust[:, :9].T)
            gust = np.stack(g, axis=1)
            ug, vgst = gust_output(g[0], g[1], g[2], w.gust[:, 9], w.gust[:, 10])
            nx, ny = air_heading_gust(ug, vgst, vg, c, s, w.wind_x + gx, w.wind_y + gy)
            vg, c, s, dchi = gust_jump(vg, c, s, nx - gx, ny - gy)
            chi = chi + dchi
            ce = ce + dchi
            gx, gy = nx, ny
        wx, wy = w.wind_x + gx, w.wind_y + gy
        lead = p.is_leader
        nxt = leader_next_phase_unit(
            phase, x, y, chi, c, s, _law_speed(p, vg), p.target_x, p.target_y, p.orbit_radius, p.orbit_direction,
            p.u_min, p.u_max,
        )  # fmt: skip
        phase = np.where(lead, nxt, phase)
        dem, u, va, lat, clip, k1 = _evaluate(p, roles, phase, x, y, chi, c, s, vg, wx, wy, ce)
        r = np.sqrt((x - p.target_x) ** 2 + (y - p.target_y) ** 2)
        inband = (np.abs(r - p.radius_expected) <= BAND * p.radius_expected) & (
            np.abs(u - p.rate_expected) <= BAND * np.abs(p.rate_expected)
        )
        last_out = np.where(inband, last_out, t)
        _sample_books(books, win, t, dt_s, x, y, k1[0], k1[1], u, va, lat, p.target_x, p.target_y)
        if traces is not None and k % trace_every == 0:
            row = k // trace_every
            for name, val in (("t", t), ("x", x), ("y", y), ("u", u), ("demand", dem), ("airspeed", va),
                              ("ground_speed", vg)):  # fmt: skip
                traces[name][row] = val
        if k == n_steps:
            break
        sat += dt_s * (u != dem)
        books.airspeed_sat_s[:] += dt_s * (clip != 0.0) * (1.0 - w.mode)

        def stage(h, kk):
            cs, ss = np.cos(chi + h * kk[2]), np.sin(chi + h * kk[2])
            state = (x + h * kk[0], y + h * kk[1], chi + h * kk[2], cs, ss, vg + h * kk[3], wx, wy, ce)
            return _evaluate(p, roles, phase, *state)[-1]

        k2 = stage(0.5 * dt_s, k1)
        k3 = stage(0.5 * dt_s, k2)
        k4 = stage(dt_s, k3)
        x, y, chi, vg = (
            q + dt_s / 6.0 * (a + 2 * b + 2 * cc + d) for q, a, b, cc, d in zip((x, y, chi, vg), k1, k2, k3, k4)
        )
        c, s = np.cos(chi), np.sin(chi)
        ce = ce * decay
        if progress is not None and k % 500 == 0:
            progress(k / n_steps)
    return BatchResult(
        duration_s, dt_s, x, y, chi, u, r, last_out, sat,
        **({} if traces is None else {f"trace_{k}": v for k, v in traces.items()}),
        wind_books=books, wind_window=win, ground_speed=vg,
    )  # fmt: skip


def _traces(n, n_steps, every):
    if not every:
        return None
    rows = n_steps // every + 1
    names = ("x", "y", "u", "demand", "airspeed", "ground_speed")
    return {"t": np.zeros(rows), **{k: np.zeros((rows, n)) for k in names}}
