"""Fast integrator: the numpy reference's RK4 fused into one numba loop, on every core.

The guidance functions are *not* re-implemented here: the pure-numpy sources in
``mission.guidance`` (the seam :func:`~mission.guidance.demand.turn_demand` and everything it
calls) are compiled by numba as they are, so the agent, the numpy reference and this kernel run
one and the same law. Results agree with ``integrate_numpy`` to rounding (tests check it).

What makes it fast (issue 11):

- each heading's cos/sin is carried as state and advanced through every RK4 stage by
  :func:`~mission.guidance.angles.rotate_small` (a polynomial, exact to rounding for the angle
  one stage turns) instead of libm cos/sin of the heading;
- vehicles are integrated in *tiles* of whole scenarios: scenarios never interact, so a tile
  runs all steps of a call on its own, with its working set in cache, and tiles run in
  parallel (``numba.prange``) with no barrier per stage. A vehicle's arithmetic does not depend
  on which tile or thread runs it, so results are identical for any ``NUMBA_NUM_THREADS``.
"""

import hashlib
import os
from collections import namedtuple
from pathlib import Path

# Threads of the OpenMP layer sleep between kernel calls instead of spinning (libgomp reads this
# when numba first loads it). Spinning workers on a shared 2-core machine made every parallel
# launch cost ~8-20 ms; passive waiting costs microseconds. A caller's own setting wins.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba  # noqa: E402  (after the environment above)
import numpy as np  # noqa: E402
from numba.core import caching  # noqa: E402

from mission.guidance import angles, demand, leader  # noqa: E402
from mission.guidance.rebind import rebound  # noqa: E402
from mission.sim.numpy_engine import BAND  # noqa: E402
from mission.sim.problem import BatchProblem  # noqa: E402
from mission.sim.result import BatchResult  # noqa: E402

# Per-vehicle arrays (N,) the kernel reads; the names are BatchProblem's.
Vehicles = namedtuple(
    "Vehicles",
    "speed u_min u_max c1 c2 neighbour is_leader target_x target_y orbit_radius orbit_direction "
    "radius_expected rate_expected",
)
# Integration state (N,), carried from one kernel call to the next: position (m), heading (rad,
# not wrapped), the heading's cos and sin, and the leader phase.
State = namedtuple("State", "x y gamma cos_gamma sin_gamma phase")
# Bookkeeping (N,): last sample time outside the 1% band (-1: never), time spent saturated, and
# the applied command and distance to the target at the latest sample.
Books = namedtuple("Books", "last_out_s saturated_s turn_rate radius")
# Sampled traces: times (K,) and per-vehicle x, y, applied command, demand (K, N).
Trace = namedtuple("Trace", "t x y u demand")

# Vehicles per tile, in whole scenarios: big enough that the per-tile overhead vanishes, small
# enough that the tile's ~30 arrays stay in L1/L2 and that the tiles share out evenly.
TILE_VEHICLES = 128
_COMPILED = {}  # guidance function -> its jitted clone


def _compile(fn):
    """njit ``fn`` with every guidance helper it calls replaced by its jitted clone (recursively).

    The clone shares ``fn``'s code object: numba compiles the source the agent runs, not a copy.
    """
    if fn not in _COMPILED:
        _COMPILED[fn] = numba.njit(inline="always")(rebound(fn, _compile))
    return _COMPILED[fn]


def guidance_sources() -> list[Path]:
    """The source files of every guidance function the kernel inlines."""
    return sorted({Path(fn.__code__.co_filename) for fn in _COMPILED})


def sources_digest(paths) -> str:
    """sha256 over the given files' names and contents."""
    h = hashlib.sha256()
    for path in paths:
        h.update(str(path).encode())
        h.update(Path(path).read_bytes())
    return h.hexdigest()


# The files whose cached kernels inline the guidance: this one and the wind kernel.
KEYED_FILES = {os.path.abspath(__file__), os.path.join(os.path.dirname(os.path.abspath(__file__)), "numba_wind.py")}


def _guidance_keyed(locator):
    """``locator`` (a numba cache locator) for this file only, its stamp covering the guidance.

    numba invalidates an on-disk cache by the stamp of the file the jitted function is in; the
    kernel inlines ``mission/guidance`` from other files, so an edited law would otherwise run
    the stale kernel compiled from the old one (it did, silently, while the leader law changed).
    """

    class GuidanceKeyed(locator):
        @classmethod
        def from_function(cls, py_func, py_file):
            if os.path.abspath(py_file) not in KEYED_FILES:
                return None
            return super().from_function(py_func, py_file)

        def get_source_stamp(self):
            return super().get_source_stamp(), sources_digest(guidance_sources())

    GuidanceKeyed.__name__ = GuidanceKeyed.__qualname__ = f"GuidanceKeyed{locator.__name__}"
    return GuidanceKeyed


# Before the cached kernels below are decorated: numba picks a function's locator then.
caching.CacheImpl._locator_classes[:0] = [
    _guidance_keyed(caching.InTreeCacheLocator),
    _guidance_keyed(caching.UserWideCacheLocator),
]


_turn_demand = _compile(demand.turn_demand)
_next_phase = _compile(leader.leader_next_phase_unit)
_rotate = _compile(angles.rotate_small)
_saturate = _compile(angles.saturate)


@numba.njit(inline="always")
def _demands(o, lead, nb, c1, c2, v, x, y, g, c, s, phase, out):
    """Unsaturated demand of every vehicle of the tile (offset ``o``) on its stage state (local
    arrays) into ``out``: the seam once per role, as the numpy reference calls it.

    Every vehicle first as a follower (a leader's ``nb`` is itself, a zero bearing: harmless), a
    branch-free loop the compiler can vectorise; then the leaders, by index, overwrite theirs.
    """
    for a in range(x.shape[0]):
        n = nb[a]
        out[a] = _turn_demand(
            False, 0.0, x[a], y[a], g[a], c[a], s[a], 0.0, x[n], y[n], g[n], c1[a], c2[a], 0.0, 0.0, 1.0, 1.0, -1.0, 1.0
        )
    for q in range(lead.shape[0]):
        a = lead[q]
        i = o + a
        out[a] = _turn_demand(
            True,
            phase[a],
            x[a],
            y[a],
            g[a],
            c[a],
            s[a],
            v.speed[i],
            x[a],
            y[a],
            g[a],
            0.0,
            0.0,
            v.target_x[i],
            v.target_y[i],
            v.orbit_radius[i],
            v.orbit_direction[i],
            v.u_min[i],
            v.u_max[i],
        )


@numba.njit(inline="always")
def _advance(c, s, g, turn, cs, ss, small):
    """cos/sin of the headings ``g`` reached by turning ``turn`` from (c, s), into (cs, ss): the
    small-angle rotation, or libm when a stage may turn more than it covers."""
    if small:
        for a in range(c.shape[0]):
            cs[a], ss[a] = _rotate(c[a], s[a], turn[a])
    else:
        for a in range(c.shape[0]):
            cs[a] = np.cos(g[a])
            ss[a] = np.sin(g[a])


@numba.njit(cache=True)
def _integrate_tile(o, e, v, st, books, trace, k0, n_steps, dt, trace_every, small):
    """Steps ``k0 .. k0 + n_steps`` of vehicles ``o .. e-1`` (whole scenarios)."""
    m = e - o
    x = st.x[o:e].copy()
    y = st.y[o:e].copy()
    g = st.gamma[o:e].copy()
    c = st.cos_gamma[o:e].copy()
    s = st.sin_gamma[o:e].copy()
    phase = st.phase[o:e].copy()
    nb = v.neighbour[o:e] - o  # local indices
    lead = np.flatnonzero(v.is_leader[o:e])
    speed = v.speed[o:e]
    u_min = v.u_min[o:e]
    u_max = v.u_max[o:e]
    c1 = v.c1[o:e]
    c2 = v.c2[o:e]
    # Trial state of the current RK4 stage, the angle it turned, and the rate sums.
    xs = np.empty(m)
    ys = np.empty(m)
    gs = np.empty(m)
    cs = np.empty(m)
    ss = np.empty(m)
    turn = np.empty(m)
    u = np.empty(m)
    dem = np.empty(m)
    ax = np.empty(m)
    ay = np.empty(m)
    ag = np.empty(m)
    for k in range(k0, k0 + n_steps + 1):
        t = k * dt
        for q in range(lead.shape[0]):
            a = lead[q]
            i = o + a
            phase[a] = _next_phase(
                phase[a],
                x[a],
                y[a],
                g[a],
                c[a],
                s[a],
                speed[a],
                v.target_x[i],
                v.target_y[i],
                v.orbit_radius[i],
                v.orbit_direction[i],
                u_min[a],
                u_max[a],
            )
        _demands(o, lead, nb, c1, c2, v, x, y, g, c, s, phase, dem)
        for a in range(m):
            i = o + a
            u[a] = _saturate(dem[a], u_min[a], u_max[a])
            r = np.sqrt((x[a] - v.target_x[i]) ** 2 + (y[a] - v.target_y[i]) ** 2)
            books.radius[i] = r
            books.turn_rate[i] = u[a]
            rexp = v.radius_expected[i]
            wexp = v.rate_expected[i]
            if not (abs(r - rexp) <= BAND * rexp and abs(u[a] - wexp) <= BAND * abs(wexp)):
                books.last_out_s[i] = t
        if trace_every > 0 and k % trace_every == 0:
            row = k // trace_every
            trace.t[row] = t
            for a in range(m):
                trace.x[row, o + a] = x[a]
                trace.y[row, o + a] = y[a]
                trace.u[row, o + a] = u[a]
                trace.demand[row, o + a] = dem[a]
        if k == k0 + n_steps:
            break
        # RK4. Stage 1 (k1) is the command just computed; each later stage evaluates the
        # guidance on the trial state built from the previous stage's rates.
        h = 0.5 * dt
        for a in range(m):
            if u[a] != dem[a]:
                books.saturated_s[o + a] += dt
            vx = speed[a] * c[a]
            vy = speed[a] * s[a]
            ax[a] = vx
            ay[a] = vy
            ag[a] = u[a]
            xs[a] = x[a] + h * vx
            ys[a] = y[a] + h * vy
            turn[a] = h * u[a]
            gs[a] = g[a] + turn[a]
        _advance(c, s, gs, turn, cs, ss, small)
        for stage in range(3):
            weight = 2.0 if stage < 2 else 1.0
            h = 0.5 * dt if stage == 0 else dt
            _demands(o, lead, nb, c1, c2, v, xs, ys, gs, cs, ss, phase, u)
            for a in range(m):
                u[a] = _saturate(u[a], u_min[a], u_max[a])
                vx = speed[a] * cs[a]
                vy = speed[a] * ss[a]
                ax[a] += weight * vx
                ay[a] += weight * vy
                ag[a] += weight * u[a]
            if stage < 2:
                for a in range(m):
                    xs[a] = x[a] + h * (speed[a] * cs[a])
                    ys[a] = y[a] + h * (speed[a] * ss[a])
                    turn[a] = h * u[a]
                    gs[a] = g[a] + turn[a]
                _advance(c, s, gs, turn, cs, ss, small)
        for a in range(m):
            x[a] += dt / 6.0 * ax[a]
            y[a] += dt / 6.0 * ay[a]
            turn[a] = dt / 6.0 * ag[a]
            g[a] += turn[a]
        _advance(c, s, g, turn, c, s, small)
    st.x[o:e] = x
    st.y[o:e] = y
    st.gamma[o:e] = g
    st.cos_gamma[o:e] = c
    st.sin_gamma[o:e] = s
    st.phase[o:e] = phase


@numba.njit(parallel=True, cache=True)
def _integrate(tiles, v, st, books, trace, k0, n_steps, dt, trace_every, small):
    for k in numba.prange(tiles.shape[0] - 1):
        _integrate_tile(tiles[k], tiles[k + 1], v, st, books, trace, k0, n_steps, dt, trace_every, small)


def tile_bounds(p: BatchProblem, size: int = TILE_VEHICLES) -> np.ndarray:
    """Tile boundaries (int64, first 0, last N): runs of whole scenarios of about ``size``
    vehicles. One tile if some out-neighbour points outside its own tile."""
    starts = np.flatnonzero(np.diff(p.scenario_index)) + 1
    bounds = [0]
    for b in starts:
        if b - bounds[-1] >= size:
            bounds.append(int(b))
    if p.n > bounds[-1] or p.n == 0:
        bounds.append(p.n)
    bounds = np.asarray(bounds, dtype=np.int64)
    tile = np.searchsorted(bounds, np.arange(p.n), side="right") - 1
    if np.any(tile[p.neighbour] != tile):
        return np.asarray([0, p.n], dtype=np.int64)
    return bounds


def _vehicles(p: BatchProblem) -> Vehicles:
    return Vehicles(*(getattr(p, name) for name in Vehicles._fields))


def integrate_numba(
    p: BatchProblem, duration_s: float, dt_s: float, trace_every: int = 0, progress=None
) -> BatchResult:
    if p.wind is not None:
        from mission.sim.numba_wind import integrate_numba_wind

        return integrate_numba_wind(p, duration_s, dt_s, trace_every, progress)
    from mission.sim import kernel_setup as ks  # it builds this module's namedtuples

    r = ks.still_run(p, duration_s, dt_s, trace_every)
    tiles = tile_bounds(p)
    # Long runs go in chunks (on trace-row boundaries) so progress can be reported without a
    # callback inside numba. A chunk's last sample is the next chunk's first: harmless, the
    # leader phase update is idempotent and saturation time is only counted on steps.
    for a, b in ks.chunk_bounds(r.n_steps, r.every, progress):
        _integrate(tiles, r.vehicles, r.state, r.books, r.trace, a, b - a, dt_s, r.every, r.small)
        if progress is not None:
            progress(b / r.n_steps)
    return ks.still_result(r, duration_s, dt_s)
