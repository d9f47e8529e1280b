"""Batch kernel in SIMD lanes, in wind: :mod:`mission.sim.numba_wind`'s RK4 on the ground state
with the lane layout of :mod:`mission.sim.lanes_engine` (neighbour state gathered once per
stage, every vehicle a follower in one branch-free loop and the leaders overwriting theirs,
unit-stride per-vehicle arrays, ``error_model="numpy"``, FMA contraction only).

The seam (``turn_demand``, ``wind_step``), the Dryden update and the gust jump are compiled
from their sources as in the numba kernel. Gust noise: the reference's counter-based generator
(vehicles.turbulence.gust_normals: SplitMix64 + Box-Muller in polynomials), made in the lane
loop from (stream key, update number), so nothing is drawn on the host and every vehicle sees
the same normals whatever the tile size or thread count. Setup: mission.sim.kernel_setup.
"""

import numba
import numpy as np

from mission.guidance import demand
from mission.sim import kernel_setup as ks
from mission.sim import lanes_engine as le
from mission.sim import numba_engine as ne
from mission.sim import numba_wind as nw
from mission.sim import wind_setup
from mission.sim.gust_noise import gust_normals
from mission.sim.lane_math import lanes_compile
from mission.sim.numpy_engine import BAND
from mission.sim.problem import BatchProblem
from vehicles.limits import G_MPS2

FAST = le.FAST
# The seam, the wind law and the gust jump with the lanes' polynomial trig (mission.sim.lane_math).
_turn_demand, _rotate, _wind_step = le._turn_demand, nw._rotate, lanes_compile(demand.wind_step)
_gust_jump, _heading_gust = lanes_compile(wind_setup.gust_jump), lanes_compile(wind_setup.air_heading_gust)
_gust_step = nw._gust_step
SMALL = nw.SMALL
# Rows of the tile's per-vehicle parameters (``wq``, (12, m), unit stride): the problem's wind
# columns are strided views (stride 5 doubles), and a strided read keeps a loop scalar.
_C1, _C2, _UMIN, _UMAX, _SPEED, _MODE, _WX, _WY, _VAMIN, _VAMAX, _LATMIN, _LATMAX = range(12)


@numba.njit(inline="always")
def _leader_speed(lead, lp, lmode, vg, lsp):
    """The speed each leader's law feeds forward, in its lane: its scenario speed in both modes (in
    ground mode the wind step flies the law's course rate at the ground speed it gets)."""
    for q in range(lead.shape[0]):
        lsp[q] = lp[0][q]


@numba.njit(inline="always")
def _evaluate(ld, nb, wq, m, x, y, chi, c, s, vg, gx, gy, ce, xn, yn, gn, dem, u, va, lat, rdem, dchi, dvg):
    """Demand, command, airspeed, controls and ground rates of every vehicle of the tile
    (``ld``: the leaders' indices, parameters, modes, phases and lane buffers; ``wq``: the
    tile's parameter rows). The course hold (``ce``) acts in the wind step, the same loop for
    leaders and followers, as in numpy_wind."""
    lead, lp, lmode, lphase, lb, lsp = ld
    le._gather(nb, x, y, chi, xn, yn, gn)
    for a in range(m):
        dem[a] = _turn_demand(False, 0.0, x[a], y[a], chi[a], c[a], s[a], 0.0, xn[a], yn[a], gn[a], wq[_C1, a],
                              wq[_C2, a], 0.0, 0.0, 1.0, 1.0, -1.0, 1.0)  # fmt: skip
    _leader_speed(lead, lp, lmode, vg, lsp)
    le._leader_demands(lead, lp, lsp, lphase, x, y, chi, c, s, lb, dem)
    for a in range(m):
        u[a] = min(max(dem[a], wq[_UMIN, a]), wq[_UMAX, a])
    for a in range(m):
        dchi[a], dvg[a], va[a], lat[a], rdem[a] = _wind_step(wq[_MODE, a], wq[_SPEED, a], vg[a], u[a], ce[a], c[a],
                                                             s[a], wq[_WX, a] + gx[a], wq[_WY, a] + gy[a],
                                                             wq[_VAMIN, a], wq[_VAMAX, a], wq[_LATMIN, a],
                                                             wq[_LATMAX, a])  # fmt: skip


@numba.njit(inline="always")
def _parameter_rows(o, e, v, wv):
    """The tile's per-vehicle parameters as unit-stride rows (the ``_C1 ..`` row names)."""
    wq = np.empty((12, e - o))
    wq[_C1], wq[_C2], wq[_UMIN], wq[_UMAX], wq[_SPEED] = v.c1[o:e], v.c2[o:e], v.u_min[o:e], v.u_max[o:e], v.speed[o:e]
    wq[_MODE], wq[_WX], wq[_WY] = wv.mode[o:e], wv.wind_x[o:e], wv.wind_y[o:e]
    wq[_VAMIN], wq[_VAMAX], wq[_LATMIN], wq[_LATMAX] = wv.va_min[o:e], wv.va_max[o:e], wv.lat_min[o:e], wv.lat_max[o:e]
    return wq


@numba.njit(inline="always")
def _tile_books(o, e, wb, win):
    """The tile's settle-window books and window as views indexed from 0: indexed by ``o + a``
    instead, a loop cannot prove its index non-negative (numba wraps negative indices) and
    stays scalar."""
    books = wind_setup.WindBooks(
        wb.d_min[o:e], wb.d_max[o:e], wb.e2_sum[o:e], wb.n_samples[o:e], wb.sweep[o:e], wb.lap_sum[o:e],
        wb.lap_rate[o:e], wb.lap_n[o:e], wb.lap_k[o:e], wb.lap_dev[o:e], wb.lap_rate_dev[o:e], wb.va_min[o:e],
        wb.va_max[o:e], wb.bank_peak[o:e], wb.airspeed_sat_s[o:e],
    )  # fmt: skip
    return books, wind_setup.Window(win.start[o:e], win.lap[o:e], win.radius[o:e], win.rate[o:e])


@numba.njit(inline="always")
def _lane_samples(m, t, dt, x, y, vg, c, s, u, va, lat, tx, ty, win, wb, dist):
    """One sample of the settle-window statistics of every vehicle of the tile: numpy_wind.
    _sample_books' arithmetic in the same order. The running sums and extremes in one loop,
    branch-free (each update selected by the window mask, so it packs); the laps' books in a
    second, which branches as numba_wind's does: a lap closes once per lap, and selected
    branch-free the lap's loads and stores kept the whole loop scalar (measured)."""
    for a in range(m):
        inw = t >= win.start[a]
        dx = x[a] - tx[a]
        dy = y[a] - ty[a]
        d = np.sqrt(dx * dx + dy * dy)
        dist[a] = d
        rel = d / win.radius[a] - 1.0
        sweep = dt * (dx * (vg[a] * s[a]) - dy * (vg[a] * c[a])) / max(d * d, 1e-12)
        wb.d_min[a] = min(wb.d_min[a], d if inw else np.inf)
        wb.d_max[a] = max(wb.d_max[a], d if inw else -np.inf)
        wb.e2_sum[a] = wb.e2_sum[a] + (rel * rel if inw else 0.0)
        wb.sweep[a] = wb.sweep[a] + (sweep if inw else 0.0)
    for a in range(m):
        inw = t >= win.start[a]
        wb.n_samples[a] = wb.n_samples[a] + (1.0 if inw else 0.0)
        wb.va_min[a] = min(wb.va_min[a], va[a] if inw else np.inf)
        wb.va_max[a] = max(wb.va_max[a], va[a] if inw else -np.inf)
        wb.bank_peak[a] = max(wb.bank_peak[a], abs(lat[a]) / G_MPS2 if inw else 0.0)
    for a in range(m):
        # numba_wind._sample's lap books, written out again: shared as an inline function over the
        # books' namedtuples, this loop cost 2.7x instead of 4.8x numba's wind kernel (measured
        # with bench/bench_kernel.py, 2026-12-25; its asm lost 43 packed ops and 5 divisions).
        if t >= win.start[a]:
            k_lap = np.floor((t - win.start[a]) / win.lap[a])
            if k_lap != wb.lap_k[a] and wb.lap_n[a] > 0:
                n = max(wb.lap_n[a], 1.0)
                wb.lap_dev[a] = max(wb.lap_dev[a], abs(wb.lap_sum[a] / n / win.radius[a] - 1.0))
                wb.lap_rate_dev[a] = max(wb.lap_rate_dev[a], abs(wb.lap_rate[a] / n - win.rate[a]) / abs(win.rate[a]))
                wb.lap_sum[a] = 0.0
                wb.lap_rate[a] = 0.0
                wb.lap_n[a] = 0.0
            wb.lap_k[a] = k_lap
            wb.lap_sum[a] += dist[a]
            wb.lap_rate[a] += u[a]
            wb.lap_n[a] += 1.0


@numba.njit(inline="always")
def _turn(c, s, chi, turn, cs, ss):
    """cos/sin after turning ``turn``: the rotation (packed, with a running max of |turn|), then
    libm for the rare turn beyond its range (a gust can swing a slow aircraft's course)."""
    big = 0.0
    for a in range(c.shape[0]):
        cs[a], ss[a] = _rotate(c[a], s[a], turn[a])
        big = max(big, abs(turn[a]))
    if big > SMALL:
        for a in range(c.shape[0]):
            if abs(turn[a]) > SMALL:
                cs[a] = np.cos(chi[a])
                ss[a] = np.sin(chi[a])


@numba.njit(inline="always")
def _gusts(m, key, wq, gq, update, g0, g1, g2, vg, c, s, chi, gx, gy, ce):
    """Gust update ``update`` of every vehicle of the tile (as numba_wind's), its noise made here;
    each vehicle's swing of the course adds to its course error ``ce``.
    ``gq``: the tile's (12, m) Dryden coefficients, one unit-stride row each (a row view of the
    (N, 12) table per vehicle would cost a reference count each and keep the loop scalar)."""
    for a in range(m):
        n0, n1, n2 = gust_normals(key[a], update)
        g0[a], g1[a], g2[a] = _gust_step(g0[a], g1[a], g2[a], n0, n1, n2, gq[0, a], gq[1, a], gq[2, a], gq[3, a],
                                         gq[4, a], gq[5, a], gq[6, a], gq[7, a], gq[8, a])  # fmt: skip
    for a in range(m):
        nx, ny = _heading_gust(g0[a], gq[9, a] * g1[a] + gq[10, a] * g2[a], vg[a], c[a], s[a], wq[_WX, a] + gx[a],
                               wq[_WY, a] + gy[a])  # fmt: skip
        vg[a], c[a], s[a], dc = _gust_jump(vg[a], c[a], s[a], nx - gx[a], ny - gy[a])
        chi[a] += dc
        ce[a] += dc
        gx[a] = nx
        gy[a] = ny


@numba.njit(cache=True, error_model="numpy", fastmath=FAST)
def _wind_tile(o, e, v, wv, st, books, wb, win, k0, n_steps, dt, every, fresh, trace_every, trace):  # noqa: C901
    """Steps ``k0 .. k0 + n_steps`` of vehicles ``o .. e-1``; ``fresh``: k0 is the run's first sample.
    One body over 80 lines for the reason lanes_engine's tile gives."""
    m = e - o
    x, y, chi, c, s, vg = (st.x[o:e].copy(), st.y[o:e].copy(), st.chi[o:e].copy(), st.c[o:e].copy(),
                           st.s[o:e].copy(), st.vg[o:e].copy())  # fmt: skip
    gx, gy, phase = st.gx[o:e].copy(), st.gy[o:e].copy(), st.phase[o:e].copy()
    g0, g1, g2 = st.g0[o:e].copy(), st.g1[o:e].copy(), st.g2[o:e].copy()
    ce, decay = st.ce[o:e].copy(), np.exp(-nw.COURSE_HOLD_GAIN * dt)  # as course_error_decay
    nb = v.neighbour[o:e] - o
    lead = np.flatnonzero(v.is_leader[o:e])
    gq = wv.gust[o:e].T.copy()
    wq, key = _parameter_rows(o, e, v, wv), wv.key[o:e].copy()
    wbt, wnt = _tile_books(o, e, wb, win)
    first_in = np.min(wnt.start) if m > 0 else np.inf
    nl = lead.shape[0]
    lphase = phase[lead]
    lb = (np.empty(nl), np.empty(nl), np.empty(nl), np.empty(nl), np.empty(nl), np.empty(nl))
    ld = (lead, le._leaders(o, lead, v), wv.mode[o + lead], lphase, lb, np.empty(nl))
    tx, ty, rexp, wexp = v.target_x[o:e], v.target_y[o:e], v.radius_expected[o:e], v.rate_expected[o:e]
    last_out, sat, air_sat, mode = books.last_out_s[o:e], books.saturated_s[o:e], wb.airspeed_sat_s[o:e], wq[_MODE]
    xs, ys, chis, cs, ss, vgs = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    dem, u, va, lat, rdem = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    dchi, dvg, turn, xn, yn, gn = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    ax, ay, achi, avg, dist = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    # Loops that write many of the tile's arrays are split (the gusts, the controls, the books):
    # LLVM packs a loop only while the runtime checks that its arrays do not overlap stay within
    # its budget, and ~10 arrays written next to ~10 read kept a loop scalar (docs/benchmarks.md).
    for k in range(k0, k0 + n_steps + 1):
        t = k * dt
        again = k == k0 and not fresh
        if every > 0 and k > 0 and k % every == 0 and not again:
            _gusts(m, key, wq, gq, np.uint64(k // every), g0, g1, g2, vg, c, s, chi, gx, gy, ce)
        _leader_speed(lead, ld[1], ld[2], vg, ld[5])
        le._next_phases(lead, ld[1], ld[5], lphase, x, y, chi, c, s, lb)
        _evaluate(ld, nb, wq, m, x, y, chi, c, s, vg, gx, gy, ce, xn, yn, gn, dem, u, va, lat, rdem, dchi, dvg)
        radius, turn_rate = books.radius[o:e], books.turn_rate[o:e]
        for a in range(m):
            r = np.sqrt((x[a] - tx[a]) ** 2 + (y[a] - ty[a]) ** 2)
            radius[a] = r
            turn_rate[a] = u[a]
            inband = (abs(r - rexp[a]) <= BAND * rexp[a]) & (abs(u[a] - wexp[a]) <= BAND * abs(wexp[a]))
            last_out[a] = last_out[a] if inband else t
        if not again and t >= first_in:  # no vehicle of the tile in its window yet: nothing to book
            _lane_samples(m, t, dt, x, y, vg, c, s, u, va, lat, tx, ty, wnt, wbt, dist)
        if trace_every > 0 and k % trace_every == 0:
            row = k // trace_every
            trace.t[row] = t
            for arr, val in ((trace.x, x), (trace.y, y), (trace.u, u), (trace.demand, dem), (trace.airspeed, va),
                             (trace.ground_speed, vg)):  # fmt: skip
                arr[row, o:e] = val
        if k == k0 + n_steps:
            break
        for a in range(m):
            sat[a] += dt if u[a] != dem[a] else 0.0
            air_sat[a] += dt if (rdem[a] != 0.0) & (mode[a] == 0.0) else 0.0
        for a in range(m):
            ax[a] = vg[a] * c[a]
            ay[a] = vg[a] * s[a]
            achi[a] = dchi[a]
            avg[a] = dvg[a]
            xs[a] = x[a] + 0.5 * dt * ax[a]
            ys[a] = y[a] + 0.5 * dt * ay[a]
            turn[a] = 0.5 * dt * dchi[a]
            chis[a] = chi[a] + turn[a]
            vgs[a] = vg[a] + 0.5 * dt * dvg[a]
        _turn(c, s, chis, turn, cs, ss)
        for stage in range(3):
            weight = 2.0 if stage < 2 else 1.0
            h = 0.5 * dt if stage == 0 else dt
            _evaluate(ld, nb, wq, m, xs, ys, chis, cs, ss, vgs, gx, gy, ce, xn, yn, gn, dem, u, va, lat, rdem,
                      dchi, dvg)  # fmt: skip
            for a in range(m):
                vx = vgs[a] * cs[a]
                vy = vgs[a] * ss[a]
                ax[a] += weight * vx
                ay[a] += weight * vy
                achi[a] += weight * dchi[a]
                avg[a] += weight * dvg[a]
                xs[a] = x[a] + h * vx
                ys[a] = y[a] + h * vy
                turn[a] = h * dchi[a]
                chis[a] = chi[a] + turn[a]
                vgs[a] = vg[a] + h * dvg[a]
            if stage < 2:
                _turn(c, s, chis, turn, cs, ss)
        for a in range(m):
            x[a] += dt / 6.0 * ax[a]
            y[a] += dt / 6.0 * ay[a]
            turn[a] = dt / 6.0 * achi[a]
            chi[a] += turn[a]
            vg[a] += dt / 6.0 * avg[a]
            ce[a] *= decay
        _turn(c, s, chi, turn, c, s)
    phase[lead] = lphase
    for arr, val in ((st.x, x), (st.y, y), (st.chi, chi), (st.c, c), (st.s, s), (st.vg, vg), (st.gx, gx),
                     (st.gy, gy), (st.phase, phase), (st.g0, g0), (st.g1, g1), (st.g2, g2), (st.ce, ce)):  # fmt: skip
        arr[o:e] = val


@numba.njit(parallel=True, cache=True, error_model="numpy", fastmath=FAST)
def _integrate(tiles, v, wv, st, books, wb, win, k0, n_steps, dt, every, fresh, trace_every, trace):
    for k in numba.prange(tiles.shape[0] - 1):
        _wind_tile(tiles[k], tiles[k + 1], v, wv, st, books, wb, win, k0, n_steps, dt, every, fresh, trace_every,
                   trace)  # fmt: skip


def integrate_lanes_wind(p: BatchProblem, duration_s, dt_s, trace_every=0, progress=None, tile_vehicles=None):
    """``integrate_numba_wind``'s contract and result, in lanes."""
    r = ks.wind_run(p, duration_s, dt_s, trace_every)
    tiles = ne.tile_bounds(p, int(tile_vehicles or le.TILE_VEHICLES))
    for a, b in ks.chunk_bounds(r.n_steps, r.every, progress):
        _integrate(tiles, r.vehicles, r.wind, r.state, r.books, r.wind_books, r.window, a, b - a, dt_s, r.gust_every,
                   a == 0, r.every, r.trace)  # fmt: skip
        if progress is not None:
            progress(b / r.n_steps)
    return ks.wind_result(r, duration_s, dt_s)
