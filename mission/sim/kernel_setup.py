"""What the numba kernels (today's ``numba`` and the SIMD ``lanes``) share around their loops:
the state, books and trace buffers they start from, the calls a run is cut into, and the
result they hand back. Kept here once so the two kernels differ only in their compiled loops
(what the side-by-side benchmark compares).
"""

from collections import namedtuple

import numpy as np

from mission.guidance import angles
from mission.sim import numba_engine as ne
from mission.sim import wind_setup
from mission.sim.problem import BatchProblem
from mission.sim.result import BatchResult

# In wind: the per-vehicle wind inputs (``key``: the gust noise stream, uint64), the ground
# state (``ce``: the course hold's course error, mission.guidance.wind) and the sampled traces.
WindV = namedtuple("WindV", "mode va_min va_max lat_min lat_max wind_x wind_y gust key")
WindState = namedtuple("WindState", "x y chi c s vg gx gy phase g0 g1 g2 ce")
WindTrace = namedtuple("WindTrace", "t x y u demand airspeed ground_speed")
StillRun = namedtuple("StillRun", "n_steps every small vehicles state books trace")
WindRun = namedtuple("WindRun", "n_steps every gust_every vehicles wind state books wind_books window trace")


def _rows(n_steps: int, every: int) -> int:
    return n_steps // every + 1 if every else 0


def still_run(p: BatchProblem, duration_s: float, dt_s: float, trace_every) -> StillRun:
    n_steps = int(round(duration_s / dt_s))
    x, y, g, phase, last_out, sat = p.fresh_state()
    every = int(trace_every or 0)
    rows, cols = _rows(n_steps, every), (p.n if every else 0)
    # The polynomial turn is exact only up to SMALL_ANGLE_RAD per stage; commands are saturated,
    # so dt * max|u| bounds every stage's turn.
    reach = np.max(np.maximum(np.abs(p.u_min), np.abs(p.u_max)), initial=0.0) * dt_s
    return StillRun(
        n_steps, every, bool(reach <= angles.SMALL_ANGLE_RAD), ne._vehicles(p),
        ne.State(x, y, g, np.cos(g), np.sin(g), phase), ne.Books(last_out, sat, np.zeros(p.n), np.zeros(p.n)),
        ne.Trace(np.zeros(rows), *(np.zeros((rows, cols)) for _ in range(4))),
    )  # fmt: skip


def still_result(r: StillRun, duration_s: float, dt_s: float) -> BatchResult:
    st, books, trace = r.state, r.books, r.trace
    traces = {f"trace_{k}": getattr(trace, k) for k in ne.Trace._fields} if r.every else {}
    return BatchResult(duration_s, dt_s, st.x, st.y, st.gamma, books.turn_rate, books.radius, *books[:2], **traces)


def wind_run(p: BatchProblem, duration_s: float, dt_s: float, trace_every) -> WindRun:
    n_steps = int(round(duration_s / dt_s))
    w = p.wind
    if w is None:
        raise ValueError("wind_run needs a batch with wind (BatchProblem.wind)")
    keys = wind_setup.gust_keys(p)
    g = wind_setup.initial_gusts(p, keys)
    x, y, chi, vg, gx, gy = wind_setup.initial_ground_state(p, g)
    every = int(trace_every or 0)
    rows = _rows(n_steps, every)
    return WindRun(
        n_steps, every, wind_setup.gust_every(p, dt_s), ne._vehicles(p),
        WindV(w.mode, w.va_min, w.va_max, w.lat_min, w.lat_max, w.wind_x, w.wind_y, np.ascontiguousarray(w.gust),
              keys),
        WindState(x, y, chi, np.cos(chi), np.sin(chi), vg, gx, gy, p.initial_phase(),
                  np.ascontiguousarray(g[:, 0]), np.ascontiguousarray(g[:, 1]), np.ascontiguousarray(g[:, 2]),
                  np.zeros(p.n)),
        ne.Books(np.full(p.n, -1.0), np.zeros(p.n), np.zeros(p.n), np.zeros(p.n)),
        wind_setup.new_books(p.n), wind_setup.settle_window(p, duration_s),
        WindTrace(np.zeros(rows), *(np.zeros((rows, p.n if every else 0)) for _ in range(6))),
    )  # fmt: skip


def wind_result(r: WindRun, duration_s: float, dt_s: float) -> BatchResult:
    st, books = r.state, r.books
    extra: dict = {f"trace_{k}": getattr(r.trace, k) for k in WindTrace._fields} if r.every else {}
    extra.update(wind_books=r.wind_books, wind_window=r.window, ground_speed=st.vg)
    return BatchResult(duration_s, dt_s, st.x, st.y, st.chi, books.turn_rate, books.radius, *books[:2], **extra)


def chunk_bounds(n_steps: int, every: int, progress) -> list[tuple[int, int]]:
    """Kernel calls ``(k0, k1)``: one, or up to 50 on trace-row boundaries when progress is
    reported (a chunk's last sample is the next one's first: the kernels do not count it twice)."""
    chunks = max(1, min(50, n_steps // 2000)) if progress is not None else 1
    q = every or 1
    bounds = sorted({min(n_steps, int(round(b / q)) * q) for b in np.linspace(0, n_steps, chunks + 1)})
    if bounds[-1] != n_steps:
        bounds.append(n_steps)
    return list(zip(bounds[:-1], bounds[1:]))
