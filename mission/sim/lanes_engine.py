"""Batch kernel in SIMD lanes (issue 27): the numba kernel's RK4 with every inner loop a
straight run over the vehicles of a tile, so LLVM packs it four doubles to a ymm register
(AVX2 + FMA on this machine; AVX-512 would give eight, the same code).

What differs from :mod:`mission.sim.numba_engine` (same law, same seam, same state):

- the neighbour's stage state (x, y, heading) is *gathered once per stage* into contiguous
  buffers, so the follower loop reads only unit-stride arrays and has no indexed load;
- every vehicle is evaluated as a follower in that one branch-free loop; the leaders (one per
  scenario) then overwrite theirs by index (the role as a mask of few lanes);
- saturation is ``min(max())``, the wrap ``a - 2 pi floor(...)`` a packed round (vroundpd), the
  heading's cos/sin the small-angle polynomial rotation;
- ``error_model="numpy"``: a float division never raises, so no loop carries an exception
  branch (the still-air kernel's divisions did, and that kept its demand loop scalar);
- ``fastmath={"contract"}``: a * b + c may fuse to one FMA (rounding once, not twice). No
  reassociation: the sums are the reference's, so the numpy oracle still holds to ~1e-12.
- the bookkeeping is written unit-stride into the per-vehicle books, not by global index.

Tiles are whole scenarios; a vehicle's arithmetic does not depend on the tile it is in or the
thread that runs it, so results are identical for any tile size and NUMBA_NUM_THREADS (tests).
In wind the same layout is :mod:`mission.sim.lanes_wind`.
"""

import os

import numba
import numpy as np

from mission.guidance import demand, leader
from mission.sim import kernel_setup as ks
from mission.sim import numba_engine as ne
from mission.sim.lane_math import lanes_compile
from mission.sim.numpy_engine import BAND
from mission.sim.problem import BatchProblem
from mission.sim.result import BatchResult

# Vehicles per tile: the ~35 tile arrays (8 B x 256 x 35 = 72 KiB) sit in L2, and a 10 000
# vehicle batch still splits into ~40 tiles to share between threads.
TILE_VEHICLES = 256
FAST = {"contract"}  # FMA only; see the module docstring

# Cached kernels here inline the guidance: key their on-disk cache by its sources too.
ne.KEYED_FILES.update(
    os.path.join(os.path.dirname(os.path.abspath(__file__)), f) for f in ("lanes_engine.py", "lanes_wind.py")
)

# The seam and the leader's phase logic with polynomial trig (mission.sim.lane_math), so that the
# leaders' lanes pack too; the rotation has no trig.
_turn_demand = lanes_compile(demand.turn_demand)
_next_phase = lanes_compile(leader.leader_next_phase_unit)
_rotate = ne._rotate


@numba.njit(inline="always")
def _gather(nb, x, y, g, xn, yn, gn):
    """The neighbour's stage state into contiguous buffers (one indexed pass per stage)."""
    for a in range(nb.shape[0]):
        n = nb[a]
        xn[a] = x[n]
        yn[a] = y[n]
        gn[a] = g[n]


@numba.njit(inline="always")
def _leaders(o, lead, v):
    """The tile's leaders' fixed parameters in contiguous arrays of their own (leader lanes):
    speed, target, orbit radius and direction, turn-rate limits."""
    i = o + lead
    return v.speed[i], v.target_x[i], v.target_y[i], v.orbit_radius[i], v.orbit_direction[i], v.u_min[i], v.u_max[i]


@numba.njit(inline="always")
def _gather_leaders(lead, x, y, g, c, s, lb):
    """The leaders' stage state into their lanes (``lb``: x, y, heading, cos, sin, demand)."""
    for q in range(lead.shape[0]):
        a = lead[q]
        lb[0][q], lb[1][q], lb[2][q], lb[3][q], lb[4][q] = x[a], y[a], g[a], c[a], s[a]


@numba.njit(inline="always")
def _leader_demands(lead, lp, speed, lphase, x, y, g, c, s, lb, out):
    """The leaders' demands through the seam's leader branch, in their own lanes (a unit-stride
    loop with no libm call: it packs), scattered into ``out`` over the followers' law."""
    _gather_leaders(lead, x, y, g, c, s, lb)
    lx, ly, lg, lc, ls, ld = lb
    _, tx, ty, rad, dirn, lo, hi = lp
    for q in range(lead.shape[0]):
        ld[q] = _turn_demand(True, lphase[q], lx[q], ly[q], lg[q], lc[q], ls[q], speed[q], lx[q], ly[q], lg[q], 0.0,
                             0.0, tx[q], ty[q], rad[q], dirn[q], lo[q], hi[q])  # fmt: skip
    for q in range(lead.shape[0]):
        out[lead[q]] = ld[q]


@numba.njit(inline="always")
def _next_phases(lead, lp, speed, lphase, x, y, g, c, s, lb):
    """Every leader's phase after this step's start (in its lanes)."""
    _gather_leaders(lead, x, y, g, c, s, lb)
    lx, ly, lg, lc, ls, _ = lb
    _, tx, ty, rad, dirn, lo, hi = lp
    for q in range(lead.shape[0]):
        lphase[q] = _next_phase(lphase[q], lx[q], ly[q], lg[q], lc[q], ls[q], speed[q], tx[q], ty[q], rad[q], dirn[q],
                                lo[q], hi[q])  # fmt: skip


@numba.njit(inline="always")
def _lane_demands(lead, lp, lphase, lb, nb, c1, c2, x, y, g, c, s, xn, yn, gn, out):
    """Unsaturated demand of every vehicle of the tile: all as followers on the gathered
    neighbour buffers (a leader's neighbour is itself: a zero bearing, harmless), then the
    leaders overwrite theirs from their own lanes."""
    _gather(nb, x, y, g, xn, yn, gn)
    for a in range(x.shape[0]):
        out[a] = _turn_demand(
            False, 0.0, x[a], y[a], g[a], c[a], s[a], 0.0, xn[a], yn[a], gn[a], c1[a], c2[a], 0.0, 0.0, 1.0, 1.0, -1.0,
            1.0,
        )  # fmt: skip
    _leader_demands(lead, lp, lp[0], lphase, x, y, g, c, s, lb, out)


@numba.njit(inline="always")
def _lane_turn(c, s, g, turn, cs, ss, small):
    """cos/sin after turning ``turn``: the rotation (packed), or libm when a stage may turn more."""
    if small:
        for a in range(c.shape[0]):
            cs[a], ss[a] = _rotate(c[a], s[a], turn[a])
    else:
        for a in range(c.shape[0]):
            cs[a] = np.cos(g[a])
            ss[a] = np.sin(g[a])


@numba.njit(inline="always")
def _lane_books(k, t, m, x, y, u, tx, ty, rexp, wexp, last_out, turn_rate, radius):
    """Distance, applied command and the 1% band of every vehicle at sample ``k`` (branch-free)."""
    for a in range(m):
        r = np.sqrt((x[a] - tx[a]) ** 2 + (y[a] - ty[a]) ** 2)
        radius[a] = r
        turn_rate[a] = u[a]
        inband = (abs(r - rexp[a]) <= BAND * rexp[a]) & (abs(u[a] - wexp[a]) <= BAND * abs(wexp[a]))
        last_out[a] = last_out[a] if inband else t


@numba.njit(cache=True, error_model="numpy", fastmath=FAST)
def _lanes_tile(o, e, v, st, books, trace, k0, n_steps, dt, trace_every, small):  # noqa: C901
    """Steps ``k0 .. k0 + n_steps`` of vehicles ``o .. e-1`` (whole scenarios).

    One function (over 80 lines) because numba keeps the tile's arrays in registers and cache
    only within one compiled body; the helpers above are inlined into it.
    """
    m = e - o
    x, y, g = st.x[o:e].copy(), st.y[o:e].copy(), st.gamma[o:e].copy()
    c, s, phase = st.cos_gamma[o:e].copy(), st.sin_gamma[o:e].copy(), st.phase[o:e].copy()
    nb = v.neighbour[o:e] - o  # local indices
    lead = np.flatnonzero(v.is_leader[o:e])
    lp, lphase = _leaders(o, lead, v), phase[lead]
    nl = lead.shape[0]
    lb = (np.empty(nl), np.empty(nl), np.empty(nl), np.empty(nl), np.empty(nl), np.empty(nl))
    speed, u_min, u_max, c1, c2 = v.speed[o:e], v.u_min[o:e], v.u_max[o:e], v.c1[o:e], v.c2[o:e]
    tx, ty, rexp, wexp = v.target_x[o:e], v.target_y[o:e], v.radius_expected[o:e], v.rate_expected[o:e]
    last_out, sat = books.last_out_s[o:e], books.saturated_s[o:e]
    xs, ys, gs, cs, ss, turn = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    u, dem, ax, ay, ag = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    xn, yn, gn = np.empty(m), np.empty(m), np.empty(m)
    for k in range(k0, k0 + n_steps + 1):
        t = k * dt
        _next_phases(lead, lp, lp[0], lphase, x, y, g, c, s, lb)
        _lane_demands(lead, lp, lphase, lb, nb, c1, c2, x, y, g, c, s, xn, yn, gn, dem)
        for a in range(m):
            u[a] = min(max(dem[a], u_min[a]), u_max[a])
        _lane_books(k, t, m, x, y, u, tx, ty, rexp, wexp, last_out, books.turn_rate[o:e], books.radius[o:e])
        if trace_every > 0 and k % trace_every == 0:
            row = k // trace_every
            trace.t[row] = t
            trace.x[row, o:e] = x
            trace.y[row, o:e] = y
            trace.u[row, o:e] = u
            trace.demand[row, o:e] = dem
        if k == k0 + n_steps:
            break
        # RK4: stage 1 is the command just computed; each later stage evaluates the guidance on
        # the trial state built from the previous stage's rates.
        h = 0.5 * dt
        for a in range(m):
            sat[a] += dt if u[a] != dem[a] else 0.0
            vx = speed[a] * c[a]
            vy = speed[a] * s[a]
            ax[a] = vx
            ay[a] = vy
            ag[a] = u[a]
            xs[a] = x[a] + h * vx
            ys[a] = y[a] + h * vy
            turn[a] = h * u[a]
            gs[a] = g[a] + turn[a]
        _lane_turn(c, s, gs, turn, cs, ss, small)
        for stage in range(3):
            weight = 2.0 if stage < 2 else 1.0
            h = 0.5 * dt if stage == 0 else dt
            _lane_demands(lead, lp, lphase, lb, nb, c1, c2, xs, ys, gs, cs, ss, xn, yn, gn, u)
            for a in range(m):
                w = min(max(u[a], u_min[a]), u_max[a])
                vx = speed[a] * cs[a]
                vy = speed[a] * ss[a]
                ax[a] += weight * vx
                ay[a] += weight * vy
                ag[a] += weight * w
                xs[a] = x[a] + h * vx
                ys[a] = y[a] + h * vy
                turn[a] = h * w
                gs[a] = g[a] + turn[a]
            if stage < 2:
                _lane_turn(c, s, gs, turn, cs, ss, small)
        for a in range(m):
            x[a] += dt / 6.0 * ax[a]
            y[a] += dt / 6.0 * ay[a]
            turn[a] = dt / 6.0 * ag[a]
            g[a] += turn[a]
        _lane_turn(c, s, g, turn, c, s, small)
    phase[lead] = lphase
    st.x[o:e], st.y[o:e], st.gamma[o:e] = x, y, g
    st.cos_gamma[o:e], st.sin_gamma[o:e], st.phase[o:e] = c, s, phase


@numba.njit(parallel=True, cache=True, error_model="numpy", fastmath=FAST)
def _integrate(tiles, v, st, books, trace, k0, n_steps, dt, trace_every, small):
    for k in numba.prange(tiles.shape[0] - 1):
        _lanes_tile(tiles[k], tiles[k + 1], v, st, books, trace, k0, n_steps, dt, trace_every, small)


def integrate_lanes(
    p: BatchProblem, duration_s: float, dt_s: float, trace_every: int = 0, progress=None, tile_vehicles=None
) -> BatchResult:
    """The batch in SIMD lanes; the same contract and result as ``integrate_numba``.
    ``tile_vehicles``: vehicles per tile (results do not depend on it)."""
    size = int(tile_vehicles or TILE_VEHICLES)
    if p.wind is not None:
        from mission.sim.lanes_wind import integrate_lanes_wind

        return integrate_lanes_wind(p, duration_s, dt_s, trace_every, progress, size)
    r = ks.still_run(p, duration_s, dt_s, trace_every)
    tiles = ne.tile_bounds(p, size)
    for a, b in ks.chunk_bounds(r.n_steps, r.every, progress):
        _integrate(tiles, r.vehicles, r.state, r.books, r.trace, a, b - a, dt_s, r.every, r.small)
        if progress is not None:
            progress(b / r.n_steps)
    return ks.still_result(r, duration_s, dt_s)
