"""Reference integrator: classic RK4 with the guidance evaluated at every stage, in numpy.

The closed loop is integrated as one coupled ODE (each follower's command depends on its
out-neighbour's stage state). Leader phases and the bookkeeping (band, saturation) are
updated once per step, at its start. Demands come from the guidance seam
(:func:`mission.guidance.demand.turn_demand`), called once for the leaders and once for the
followers; headings' cos/sin are libm calls here (the kernel carries them, this checks it).
"""

import numpy as np

from mission.guidance.angles import saturate
from mission.guidance.demand import turn_demand
from mission.guidance.leader import leader_next_phase
from mission.sim.problem import BatchProblem
from mission.sim.result import BatchResult

BAND = 0.01  # docs/reference/summary.md#convergence: within 1% of the expected radius and rate


class _Roles:
    """Index sets of leaders and followers and their fixed parameters, gathered once per run."""

    def __init__(self, p: BatchProblem):
        self.lead = np.flatnonzero(p.is_leader)
        self.foll = np.flatnonzero(~p.is_leader)
        self.nb = p.neighbour[self.foll]
        L, F = self.lead, self.foll
        self.lead_fixed = (p.speed[L], p.target_x[L], p.target_y[L], p.orbit_radius[L], p.orbit_direction[L])
        self.lead_limits = (p.u_min[L], p.u_max[L])
        self.foll_fixed = (p.speed[F], p.c1[F], p.c2[F])


def demands(p: BatchProblem, phase, x, y, g, cg=None, sg=None, roles: _Roles | None = None, law_speed=None):
    """Unsaturated turn-rate demand of every vehicle (rad/s). ``cg``/``sg``: cos/sin of g.

    ``law_speed`` (N,): what the leaders' law feeds forward instead of the scenario speed (in wind
    the scenario speed too: mission.sim.numpy_wind._law_speed); followers' law does not use a speed."""
    cg = np.cos(g) if cg is None else cg
    sg = np.sin(g) if sg is None else sg
    r = _Roles(p) if roles is None else roles
    out = np.empty(p.n)
    L, F, j = r.lead, r.foll, r.nb
    speed, tx, ty, rad, dirn = r.lead_fixed
    if law_speed is not None:
        speed = law_speed[L]
    xl, yl, gl = x[L], y[L], g[L]
    lo, hi = r.lead_limits
    out[L] = turn_demand(
        True, phase[L], xl, yl, gl, cg[L], sg[L], speed, xl, yl, gl, 0.0, 0.0, tx, ty, rad, dirn, lo, hi
    )
    speed, c1, c2 = r.foll_fixed
    out[F] = turn_demand(
        False, 0.0, x[F], y[F], g[F], cg[F], sg[F], speed, x[j], y[j], g[j], c1, c2, 0.0, 0.0, 1.0, 1.0, -1.0, 1.0
    )
    return out


def _rates(p, roles, phase, x, y, g):
    cg, sg = np.cos(g), np.sin(g)
    u = saturate(demands(p, phase, x, y, g, cg, sg, roles), p.u_min, p.u_max)
    return p.speed * cg, p.speed * sg, u


def integrate_numpy(
    p: BatchProblem, duration_s: float, dt_s: float, trace_every: int = 0, progress=None
) -> BatchResult:
    if p.wind is not None:
        from mission.sim.numpy_wind import integrate_numpy_wind

        return integrate_numpy_wind(p, duration_s, dt_s, trace_every, progress)
    n_steps = int(round(duration_s / dt_s))
    x, y, g, phase, last_out, sat = p.fresh_state()
    traces = _trace_buffers(p.n, n_steps, trace_every)
    lead = p.is_leader
    roles = _Roles(p)
    for k in range(n_steps + 1):
        t = k * dt_s
        phase = np.where(
            lead,
            leader_next_phase(
                phase, x, y, g, p.speed, p.target_x, p.target_y, p.orbit_radius, p.orbit_direction, p.u_min, p.u_max
            ),
            phase,
        )
        d = demands(p, phase, x, y, g, roles=roles)
        u = saturate(d, p.u_min, p.u_max)
        r = np.sqrt((x - p.target_x) ** 2 + (y - p.target_y) ** 2)
        inband = (np.abs(r - p.radius_expected) <= BAND * p.radius_expected) & (
            np.abs(u - p.rate_expected) <= BAND * np.abs(p.rate_expected)
        )
        last_out = np.where(inband, last_out, t)
        if traces is not None and k % trace_every == 0:
            row = k // trace_every
            for name, val in (("t", t), ("x", x), ("y", y), ("u", u), ("demand", d)):
                traces[name][row] = val
        if k == n_steps:
            break
        sat += dt_s * (u != d)
        # RK4 with the stage-1 command already computed.
        k1 = (p.speed * np.cos(g), p.speed * np.sin(g), u)
        k2 = _rates(p, roles, phase, x + 0.5 * dt_s * k1[0], y + 0.5 * dt_s * k1[1], g + 0.5 * dt_s * k1[2])
        k3 = _rates(p, roles, phase, x + 0.5 * dt_s * k2[0], y + 0.5 * dt_s * k2[1], g + 0.5 * dt_s * k2[2])
        k4 = _rates(p, roles, phase, x + dt_s * k3[0], y + dt_s * k3[1], g + dt_s * k3[2])
        x = x + dt_s / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        y = y + dt_s / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        g = g + dt_s / 6.0 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
        if progress is not None and k % 500 == 0:
            progress(k / n_steps)
    return BatchResult(
        duration_s,
        dt_s,
        x,
        y,
        g,
        u,
        r,
        last_out,
        sat,
        **({} if traces is None else {f"trace_{k}": v for k, v in traces.items()}),
    )


def _trace_buffers(n, n_steps, every):
    if not every:
        return None
    rows = n_steps // every + 1
    return {
        "t": np.zeros(rows),
        "x": np.zeros((rows, n)),
        "y": np.zeros((rows, n)),
        "u": np.zeros((rows, n)),
        "demand": np.zeros((rows, n)),
    }
