"""Fast integrator: the numpy reference's RK4 fused into one numba loop.

The guidance functions are *not* re-implemented here: the pure-numpy sources in
``mission.guidance`` are compiled by numba as they are (they use only ufuncs and arithmetic),
so the agent, the numpy reference and this kernel run one and the same law. Results agree
with ``integrate_numpy`` to rounding (tests check it).
"""

import types

import numba
import numpy as np

from mission.guidance import angles, cc_path, follower, leader
from mission.sim.numpy_engine import BAND
from mission.sim.problem import BatchProblem
from mission.sim.result import BatchResult


def _compile(fn, **deps):
    """njit ``fn`` with the module-level helpers it calls replaced by their jitted versions."""
    env = dict(fn.__globals__)
    env.update(deps)
    clone = types.FunctionType(fn.__code__, env, fn.__name__, fn.__defaults__, fn.__closure__)
    return numba.njit(inline="always")(clone)


_wrap = _compile(angles.wrap)
_follower_demand = _compile(follower.follower_demand_unit, wrap=_wrap)
_cc_arc = _compile(cc_path.cc_arc_turn_rate, cc_curvature=_compile(cc_path.cc_curvature))
_hold = _compile(leader.orbit_hold_turn_rate, wrap=_wrap)
_next_phase = _compile(
    leader.leader_next_phase, orbit_errors=_compile(leader.orbit_errors, wrap=_wrap), cc_arc_turn_rate=_cc_arc
)


@numba.njit(inline="always")
def _demand(i, phase, x, y, g, cg, sg, speed, c1, c2, nb, lead, tx, ty, rad, dirn):
    if lead[i]:
        if phase[i] >= 0.5:
            return _hold(x[i], y[i], g[i], speed[i], tx[i], ty[i], rad[i], dirn[i], leader.HOLD_K_CHI, leader.HOLD_K_R)
        return _cc_arc(x[i], y[i], g[i], speed[i], tx[i], ty[i], rad[i], dirn[i])
    j = nb[i]
    dx = x[j] - x[i]
    dy = y[j] - y[i]
    r = max(np.hypot(dx, dy), 1e-300)  # as follower.los_unit
    return _follower_demand(g[i], g[j], dx / r, dy / r, cg[i], sg[i], c1[i], c2[i])


@numba.njit(cache=True)
def _integrate(
    x,
    y,
    g,
    phase,
    speed,
    umin,
    umax,
    c1,
    c2,
    nb,
    lead,
    tx,
    ty,
    rad,
    dirn,
    rexp,
    wexp,
    n_steps,
    dt,
    trace_every,
    tr_t,
    tr_x,
    tr_y,
    tr_u,
    tr_d,
    last_out,
    sat,
    u_out,
    r_out,
):
    n = x.shape[0]
    u1 = np.empty(n)
    d1 = np.empty(n)
    xs = np.empty(n)
    ys = np.empty(n)
    gs = np.empty(n)
    cg = np.empty(n)
    sg = np.empty(n)
    ax = np.empty(n)
    ay = np.empty(n)
    ag = np.empty(n)
    for k in range(n_steps + 1):
        t = k * dt
        for i in range(n):
            if lead[i]:
                phase[i] = _next_phase(
                    phase[i], x[i], y[i], g[i], speed[i], tx[i], ty[i], rad[i], dirn[i], umin[i], umax[i]
                )
            cg[i] = np.cos(g[i])
            sg[i] = np.sin(g[i])
        for i in range(n):
            d = _demand(i, phase, x, y, g, cg, sg, speed, c1, c2, nb, lead, tx, ty, rad, dirn)
            d1[i] = d
            u1[i] = min(max(d, umin[i]), umax[i])
            r = np.hypot(x[i] - tx[i], y[i] - ty[i])
            r_out[i] = r
            inband = abs(r - rexp[i]) <= BAND * rexp[i] and abs(u1[i] - wexp[i]) <= BAND * abs(wexp[i])
            if not inband:
                last_out[i] = t
        if trace_every > 0 and k % trace_every == 0:
            row = k // trace_every
            tr_t[row] = t
            for i in range(n):
                tr_x[row, i] = x[i]
                tr_y[row, i] = y[i]
                tr_u[row, i] = u1[i]
                tr_d[row, i] = d1[i]
        if k == n_steps:
            break
        # RK4. Stage 1 (k1) is the command just computed; each later stage evaluates the
        # guidance on the trial state built from the previous stage's rates.
        for i in range(n):
            if u1[i] != d1[i]:
                sat[i] += dt
            vx = speed[i] * cg[i]
            vy = speed[i] * sg[i]
            ax[i] = vx
            ay[i] = vy
            ag[i] = u1[i]
            xs[i] = x[i] + 0.5 * dt * vx
            ys[i] = y[i] + 0.5 * dt * vy
            gs[i] = g[i] + 0.5 * dt * u1[i]
        for stage in range(3):
            weight = 2.0 if stage < 2 else 1.0
            h_next = 0.5 * dt if stage == 0 else dt
            for i in range(n):
                cg[i] = np.cos(gs[i])
                sg[i] = np.sin(gs[i])
            for i in range(n):
                d = _demand(i, phase, xs, ys, gs, cg, sg, speed, c1, c2, nb, lead, tx, ty, rad, dirn)
                d1[i] = min(max(d, umin[i]), umax[i])
            for i in range(n):
                vx = speed[i] * cg[i]
                vy = speed[i] * sg[i]
                ax[i] += weight * vx
                ay[i] += weight * vy
                ag[i] += weight * d1[i]
                if stage < 2:
                    xs[i] = x[i] + h_next * vx
                    ys[i] = y[i] + h_next * vy
                    gs[i] = g[i] + h_next * d1[i]
        for i in range(n):
            x[i] += dt / 6.0 * ax[i]
            y[i] += dt / 6.0 * ay[i]
            g[i] += dt / 6.0 * ag[i]
    for i in range(n):
        u_out[i] = u1[i]


def integrate_numba(
    p: BatchProblem, duration_s: float, dt_s: float, trace_every: int = 0, progress=None
) -> BatchResult:
    n_steps = int(round(duration_s / dt_s))
    x, y, g, phase, last_out, sat = p.fresh_state()
    u_out = np.zeros(p.n)
    r_out = np.zeros(p.n)
    every = int(trace_every or 0)
    rows = n_steps // every + 1 if every else 0
    tr = [np.zeros(rows)] + [np.zeros((rows, p.n)) for _ in range(4)]
    # Long runs go in chunks (on trace-row boundaries) so progress can be reported without a
    # callback inside numba. A chunk's last sample is the next chunk's first: harmless, the
    # leader phase update is idempotent and saturation time is only counted on steps.
    chunks = max(1, min(50, n_steps // 2000)) if progress is not None else 1
    q = every or 1
    bounds = sorted({min(n_steps, int(round(b / q)) * q) for b in np.linspace(0, n_steps, chunks + 1)})
    if bounds[-1] != n_steps:
        bounds.append(n_steps)
    for a, b in zip(bounds[:-1], bounds[1:]):
        steps = b - a
        lo = np.full(p.n, -1.0)
        c_rows = steps // every + 1 if every else 1
        trc = [np.zeros(c_rows)] + [np.zeros((c_rows, p.n if every else 1)) for _ in range(4)]
        _integrate(
            x,
            y,
            g,
            phase,
            p.speed,
            p.u_min,
            p.u_max,
            p.c1,
            p.c2,
            p.neighbour,
            p.is_leader,
            p.target_x,
            p.target_y,
            p.orbit_radius,
            p.orbit_direction,
            p.radius_expected,
            p.rate_expected,
            steps,
            dt_s,
            every,
            *trc,
            lo,
            sat,
            u_out,
            r_out,
        )
        t0 = a * dt_s
        last_out = np.where(lo >= 0, lo + t0, last_out)
        if every:
            r0 = a // every
            n_rows = min(c_rows, rows - r0)
            tr[0][r0 : r0 + n_rows] = trc[0][:n_rows] + t0
            for full, part in zip(tr[1:], trc[1:]):
                full[r0 : r0 + n_rows] = part[:n_rows]
        if progress is not None:
            progress(b / n_steps)
    traces = {}
    if every:
        traces = dict(trace_t=tr[0], trace_x=tr[1], trace_y=tr[2], trace_u=tr[3], trace_demand=tr[4])
    return BatchResult(duration_s, dt_s, x, y, g, u_out, r_out, last_out, sat, **traces)
