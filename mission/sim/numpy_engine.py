"""Reference integrator: classic RK4 with the guidance evaluated at every stage, in numpy.

The closed loop is integrated as one coupled ODE (each follower's command depends on its
out-neighbour's stage state). Leader phases and the bookkeeping (band, saturation) are
updated once per step, at its start.
"""

import numpy as np

from mission.guidance.cc_path import cc_arc_turn_rate
from mission.guidance.follower import follower_demand_unit, los_unit
from mission.guidance.leader import leader_next_phase, orbit_hold_turn_rate
from mission.sim.problem import BatchProblem
from mission.sim.result import BatchResult

BAND = 0.01  # SPEC §5: within 1% of the expected radius and rate


def demands(p: BatchProblem, phase, x, y, g, cg=None, sg=None):
    """Unsaturated turn-rate demand of every vehicle (rad/s). ``cg``/``sg``: cos/sin of g."""
    cg = np.cos(g) if cg is None else cg
    sg = np.sin(g) if sg is None else sg
    j = p.neighbour
    lc, ls = los_unit(x, y, x[j], y[j])
    follower = follower_demand_unit(g, g[j], lc, ls, cg, sg, p.c1, p.c2)
    join = cc_arc_turn_rate(x, y, g, p.speed, p.target_x, p.target_y, p.orbit_radius, p.orbit_direction)
    hold = orbit_hold_turn_rate(x, y, g, p.speed, p.target_x, p.target_y, p.orbit_radius, p.orbit_direction)
    leader = np.where(phase >= 0.5, hold, join)
    return np.where(p.is_leader, leader, follower)


def _rates(p, phase, x, y, g):
    cg, sg = np.cos(g), np.sin(g)
    u = np.minimum(np.maximum(demands(p, phase, x, y, g, cg, sg), p.u_min), p.u_max)
    return p.speed * cg, p.speed * sg, u


def integrate_numpy(
    p: BatchProblem, duration_s: float, dt_s: float, trace_every: int = 0, progress=None
) -> BatchResult:
    n_steps = int(round(duration_s / dt_s))
    x, y, g, phase, last_out, sat = p.fresh_state()
    traces = _trace_buffers(p.n, n_steps, trace_every)
    lead = p.is_leader
    for k in range(n_steps + 1):
        t = k * dt_s
        phase = np.where(
            lead,
            leader_next_phase(
                phase, x, y, g, p.speed, p.target_x, p.target_y, p.orbit_radius, p.orbit_direction, p.u_min, p.u_max
            ),
            phase,
        )
        d = demands(p, phase, x, y, g)
        u = np.minimum(np.maximum(d, p.u_min), p.u_max)
        r = np.hypot(x - p.target_x, y - p.target_y)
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
        k2 = _rates(p, phase, x + 0.5 * dt_s * k1[0], y + 0.5 * dt_s * k1[1], g + 0.5 * dt_s * k1[2])
        k3 = _rates(p, phase, x + 0.5 * dt_s * k2[0], y + 0.5 * dt_s * k2[1], g + 0.5 * dt_s * k2[2])
        k4 = _rates(p, phase, x + dt_s * k3[0], y + dt_s * k3[1], g + dt_s * k3[2])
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
