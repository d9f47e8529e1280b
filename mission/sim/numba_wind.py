"""Fast integrator in wind: :mod:`mission.sim.numpy_wind`'s RK4 fused into one numba loop.

As in still air (:mod:`mission.sim.numba_engine`), the guidance is not re-implemented: the seam
(``turn_demand``, ``wind_step``), the wind law (mission.guidance.wind), the Dryden update
(vehicles.turbulence) and the gust jump (mission.sim.wind_setup) are compiled from their sources;
headings' cos/sin are carried and turned by the small-angle rotation; tiles of whole scenarios
run in parallel. ``error_model="numpy"``: a float division never raises, so the inner loops
have no exception branch and vectorise (2x; no division here can be by zero anyway). Gust noise
is the reference's counter-based generator (vehicles.turbulence.gust_normals), evaluated in
the loop per vehicle and update: nothing is drawn on the host. The bookkeeping below mirrors
``numpy_wind._sample_books`` (tests hold them equal). Setup and result: mission.sim.kernel_setup.
"""

import numba
import numpy as np

from mission.guidance import demand, leader
from mission.guidance.wind import COURSE_HOLD_GAIN
from mission.sim import kernel_setup as ks
from mission.sim import numba_engine as ne
from mission.sim import wind_setup
from mission.sim.gust_noise import gust_normals
from mission.sim.numpy_engine import BAND
from mission.sim.problem import BatchProblem
from mission.sim.result import BatchResult
from vehicles import turbulence
from vehicles.limits import G_MPS2

# The names the kernels' on-disk caches of earlier versions pickled their argument types under: an
# index that names a missing class fails to load (AttributeError) instead of being recompiled.
WindV, State, Trace = ks.WindV, ks.WindState, ks.WindTrace

_turn_demand = ne._compile(demand.turn_demand)
_wind_step = ne._compile(demand.wind_step)
_next_phase = ne._compile(leader.leader_next_phase_unit)
_rotate = ne._compile(ne.angles.rotate_small)
_saturate = ne._compile(ne.angles.saturate)
_gust_step = ne._compile(turbulence.gust_step)
_gust_jump = ne._compile(wind_setup.gust_jump)
_heading_gust = ne._compile(wind_setup.air_heading_gust)
SMALL = ne.angles.SMALL_ANGLE_RAD


@numba.njit(inline="always")
def _evaluate(o, lead, nb, v, wv, m, x, y, chi, c, s, vg, gx, gy, phase, ce, dem, u, va, lat, rdem, dchi, dvg):
    """Demand, command, airspeed, controls and ground rates of every vehicle of the tile."""
    for a in range(m):
        n = nb[a]
        dem[a] = _turn_demand(False, 0.0, x[a], y[a], chi[a], c[a], s[a], 0.0, x[n], y[n], chi[n],
                              v.c1[o + a], v.c2[o + a], 0.0, 0.0, 1.0, 1.0, -1.0, 1.0)  # fmt: skip
    for q in range(lead.shape[0]):
        a = lead[q]
        i = o + a
        sp = v.speed[i]  # the scenario speed in both modes (wind_step flies u V_g / v in ground mode)
        dem[a] = _turn_demand(True, phase[a], x[a], y[a], chi[a], c[a], s[a], sp, x[a], y[a], chi[a], 0.0, 0.0,
                              v.target_x[i], v.target_y[i], v.orbit_radius[i], v.orbit_direction[i],
                              v.u_min[i], v.u_max[i])  # fmt: skip
    for a in range(m):
        i = o + a
        u[a] = _saturate(dem[a], v.u_min[i], v.u_max[i])
        dchi[a], dvg[a], va[a], lat[a], rdem[a] = _wind_step(wv.mode[i], v.speed[i], vg[a], u[a], ce[a], c[a], s[a],
                                                             wv.wind_x[i] + gx[a], wv.wind_y[i] + gy[a],
                                                             wv.va_min[i], wv.va_max[i], wv.lat_min[i],
                                                             wv.lat_max[i])  # fmt: skip


@numba.njit(inline="always")
def _sample(i, t, dt, x, y, vx, vy, u, va, lat, tx, ty, win, wb):
    """One sample of the settle-window statistics for vehicle ``i`` (as numpy_wind's)."""
    if not t >= win.start[i]:
        return
    dx = x - tx
    dy = y - ty
    d = np.sqrt(dx * dx + dy * dy)
    rel = d / win.radius[i] - 1.0
    wb.d_min[i] = min(wb.d_min[i], d)
    wb.d_max[i] = max(wb.d_max[i], d)
    wb.e2_sum[i] += rel**2
    wb.n_samples[i] += 1.0
    wb.sweep[i] += dt * (dx * vy - dy * vx) / max(d * d, 1e-12)
    k_lap = np.floor((t - win.start[i]) / win.lap[i])
    if k_lap != wb.lap_k[i] and wb.lap_n[i] > 0:
        n = max(wb.lap_n[i], 1.0)
        wb.lap_dev[i] = max(wb.lap_dev[i], abs(wb.lap_sum[i] / n / win.radius[i] - 1.0))
        wb.lap_rate_dev[i] = max(wb.lap_rate_dev[i], abs(wb.lap_rate[i] / n - win.rate[i]) / abs(win.rate[i]))
        wb.lap_sum[i] = 0.0
        wb.lap_rate[i] = 0.0
        wb.lap_n[i] = 0.0
    wb.lap_k[i] = k_lap
    wb.lap_sum[i] += d
    wb.lap_rate[i] += u
    wb.lap_n[i] += 1.0
    wb.va_min[i] = min(wb.va_min[i], va)
    wb.va_max[i] = max(wb.va_max[i], va)
    wb.bank_peak[i] = max(wb.bank_peak[i], abs(lat) / G_MPS2)


@numba.njit(inline="always")
def _turn(c, s, chi, turn, cs, ss):
    """cos/sin after turning ``turn``: the small-angle rotation (a loop the compiler vectorises),
    then libm for the rare turn beyond its range (a gust can swing a slow aircraft's course)."""
    big = 0.0
    for a in range(c.shape[0]):
        cs[a], ss[a] = _rotate(c[a], s[a], turn[a])
        big = max(big, abs(turn[a]))
    if big > SMALL:
        for a in range(c.shape[0]):
            if abs(turn[a]) > SMALL:
                cs[a] = np.cos(chi[a])
                ss[a] = np.sin(chi[a])


@numba.njit(cache=True, error_model="numpy")
def _wind_tile(o, e, v, wv, st, books, wb, win, k0, n_steps, dt, every, fresh, trace_every, trace):
    """Steps ``k0 .. k0 + n_steps`` of vehicles ``o .. e-1``; ``fresh``: k0 is the run's first
    sample (else it was sampled at the end of the previous call and is not sampled again).

    One long function on purpose, like the still-air kernel's: the tile's working arrays live in
    it and the per-stage loops are fused over them; split into calls, numba passes ~30 arrays per
    stage and the loops no longer share their loads."""
    m = e - o
    x, y, chi, c, s, vg = (st.x[o:e].copy(), st.y[o:e].copy(), st.chi[o:e].copy(), st.c[o:e].copy(),
                           st.s[o:e].copy(), st.vg[o:e].copy())  # fmt: skip
    gx, gy, phase = st.gx[o:e].copy(), st.gy[o:e].copy(), st.phase[o:e].copy()
    g0, g1, g2 = st.g0[o:e].copy(), st.g1[o:e].copy(), st.g2[o:e].copy()
    ce, decay = st.ce[o:e].copy(), np.exp(-COURSE_HOLD_GAIN * dt)  # as course_error_decay
    nb = v.neighbour[o:e] - o
    lead = np.flatnonzero(v.is_leader[o:e])
    xs, ys, chis, cs, ss, vgs = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    dem, u, va, lat, rdem = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    dchi, dvg, turn = np.empty(m), np.empty(m), np.empty(m)
    ax, ay, achi, avg = np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    for k in range(k0, k0 + n_steps + 1):
        t = k * dt
        again = k == k0 and not fresh
        if every > 0 and k > 0 and k % every == 0 and not again:
            update = np.uint64(k // every)
            for a in range(m):
                i = o + a
                q = wv.gust[i]
                n0, n1, n2 = gust_normals(wv.key[i], update)
                g0[a], g1[a], g2[a] = _gust_step(g0[a], g1[a], g2[a], n0, n1, n2, q[0], q[1], q[2], q[3], q[4], q[5],
                                                 q[6], q[7], q[8])  # fmt: skip
                nx, ny = _heading_gust(g0[a], q[9] * g1[a] + q[10] * g2[a], vg[a], c[a], s[a],
                                       wv.wind_x[i] + gx[a], wv.wind_y[i] + gy[a])  # fmt: skip
                vg[a], c[a], s[a], dc = _gust_jump(vg[a], c[a], s[a], nx - gx[a], ny - gy[a])
                chi[a] += dc
                ce[a] += dc
                gx[a] = nx
                gy[a] = ny
        for q in range(lead.shape[0]):
            a = lead[q]
            i = o + a
            sp = v.speed[i]
            phase[a] = _next_phase(phase[a], x[a], y[a], chi[a], c[a], s[a], sp, v.target_x[i], v.target_y[i],
                                   v.orbit_radius[i], v.orbit_direction[i], v.u_min[i], v.u_max[i])  # fmt: skip
        _evaluate(o, lead, nb, v, wv, m, x, y, chi, c, s, vg, gx, gy, phase, ce, dem, u, va, lat, rdem, dchi, dvg)
        for a in range(m):
            i = o + a
            r = np.sqrt((x[a] - v.target_x[i]) ** 2 + (y[a] - v.target_y[i]) ** 2)
            books.radius[i] = r
            books.turn_rate[i] = u[a]
            rexp = v.radius_expected[i]
            wexp = v.rate_expected[i]
            if not (abs(r - rexp) <= BAND * rexp and abs(u[a] - wexp) <= BAND * abs(wexp)):
                books.last_out_s[i] = t
            if not again:
                _sample(i, t, dt, x[a], y[a], vg[a] * c[a], vg[a] * s[a], u[a], va[a], lat[a], v.target_x[i],
                        v.target_y[i], win, wb)  # fmt: skip
        if trace_every > 0 and k % trace_every == 0:
            row = k // trace_every
            trace.t[row] = t
            for a in range(m):
                for arr, val in ((trace.x, x[a]), (trace.y, y[a]), (trace.u, u[a]), (trace.demand, dem[a]),
                                 (trace.airspeed, va[a]), (trace.ground_speed, vg[a])):  # fmt: skip
                    arr[row, o + a] = val
        if k == k0 + n_steps:
            break
        for a in range(m):
            i = o + a
            if u[a] != dem[a]:
                books.saturated_s[i] += dt
            if rdem[a] != 0.0 and wv.mode[i] == 0.0:
                wb.airspeed_sat_s[i] += dt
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
            _evaluate(o, lead, nb, v, wv, m, xs, ys, chis, cs, ss, vgs, gx, gy, phase, ce, dem, u, va, lat, rdem,
                      dchi, dvg)  # fmt: skip
            for a in range(m):
                vx = vgs[a] * cs[a]
                vy = vgs[a] * ss[a]
                ax[a] += weight * vx
                ay[a] += weight * vy
                achi[a] += weight * dchi[a]
                avg[a] += weight * dvg[a]
                if stage < 2:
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
    for arr, val in ((st.x, x), (st.y, y), (st.chi, chi), (st.c, c), (st.s, s), (st.vg, vg), (st.gx, gx),
                     (st.gy, gy), (st.phase, phase), (st.g0, g0), (st.g1, g1), (st.g2, g2), (st.ce, ce)):  # fmt: skip
        arr[o:e] = val


@numba.njit(parallel=True, cache=True, error_model="numpy")
def _integrate(tiles, v, wv, st, books, wb, win, k0, n_steps, dt, every, fresh, trace_every, trace):
    for k in numba.prange(tiles.shape[0] - 1):
        _wind_tile(tiles[k], tiles[k + 1], v, wv, st, books, wb, win, k0, n_steps, dt, every, fresh, trace_every,
                   trace)  # fmt: skip


def integrate_numba_wind(p: BatchProblem, duration_s, dt_s, trace_every=0, progress=None) -> BatchResult:
    r = ks.wind_run(p, duration_s, dt_s, trace_every)
    tiles = ne.tile_bounds(p)
    for a, b in ks.chunk_bounds(r.n_steps, r.every, progress):
        _integrate(tiles, r.vehicles, r.wind, r.state, r.books, r.wind_books, r.window, a, b - a, dt_s, r.gust_every,
                   a == 0, r.every, r.trace)  # fmt: skip
        if progress is not None:
            progress(b / r.n_steps)
    return ks.wind_result(r, duration_s, dt_s)
