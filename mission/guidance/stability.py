"""Local stability of one follower edge i -> j, with the range r_ij kept (docs/guides/guidance.md).

The paper's Zubov argument treats (e1, e2) as a closed 2-state system, but e2's dynamics
contain r_ij, which is itself a state. With j on its steady orbit (speed v_j, rate omega) the
relative motion of i in j's rotating frame is exactly the autonomous 3-state system

    e1' = omega - g
    e2' = (v_j sin(e1 - e2) + v_i sin e2) / r - g
    r'  = v_j cos(e1 - e2) - v_i cos e2,        g = C1 e1 + C2 sin e2,

whose equilibria are Lemma 2's configurations P_i = alpha P_j. We find them all (1-D root
search along the Lemma 2 family) and linearise. Stability depends only on k = v_i/v_j,
C1/|omega| and C2/|omega|.
"""

import numpy as np

from mission.guidance.angles import wrap

_GRID = 4001


def lemma2_geometry(e1, speed_i, speed_j, omega):
    """Along the Lemma 2 family: e2 (rad) and r_ij (m) for heading offsets ``e1`` (array)."""
    s = np.sign(omega)
    radius_j = speed_j / abs(omega)
    radius_i = speed_i / abs(omega)
    # j at angle 0 on its orbit, heading s*pi/2; i at angle -e1 with heading gamma_j - e1.
    pjx, pjy = radius_j, 0.0
    pix, piy = radius_i * np.cos(-e1), radius_i * np.sin(-e1)
    gamma_i = s * 0.5 * np.pi - e1
    los = np.arctan2(pjy - piy, pjx - pix)
    return wrap(los - gamma_i), np.hypot(pjx - pix, pjy - piy)


def edge_equilibria(speed_i, speed_j, omega, c1, c2):
    """All equilibria (e1, e2, r) of the edge with e1 in [-pi, pi), as an (M, 3) array."""
    e1 = np.linspace(-np.pi, np.pi, _GRID, endpoint=False)

    def residual(a):
        e2, _ = lemma2_geometry(a, speed_i, speed_j, omega)
        return c1 * a + c2 * np.sin(e2) - omega

    f = residual(e1)
    _, r = lemma2_geometry(e1, speed_i, speed_j, omega)
    roots = []
    for k in np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) <= 0):
        lo, hi = e1[k], e1[k + 1]
        if min(r[k], r[k + 1]) < 1e-9 * speed_j / abs(omega):
            continue  # i on top of j: the bearing is undefined there
        flo = f[k]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            fm = residual(mid)
            if np.sign(fm) == np.sign(flo):
                lo, flo = mid, fm
            else:
                hi = mid
        root = 0.5 * (lo + hi)
        if abs(residual(root)) < 1e-6 * (abs(omega) + c1 + c2):
            e2, rr = lemma2_geometry(root, speed_i, speed_j, omega)
            roots.append((root, float(e2), float(rr)))
    return np.array(roots, dtype=float).reshape(-1, 3)


def edge_jacobian(e1, e2, r, speed_i, speed_j, c1, c2):
    """3x3 Jacobian of (e1', e2', r') at a point (unsaturated law)."""
    vi, vj = speed_i, speed_j
    a = e1 - e2
    dg1, dg2 = c1, c2 * np.cos(e2)
    lat = vj * np.sin(a) + vi * np.sin(e2)
    return np.array(
        [
            [-dg1, -dg2, 0.0],
            [vj * np.cos(a) / r - dg1, (-vj * np.cos(a) + vi * np.cos(e2)) / r - dg2, -lat / r**2],
            [-vj * np.sin(a), vj * np.sin(a) + vi * np.sin(e2), 0.0],
        ]
    )


def edge_stability(speed_i, speed_j, omega, c1, c2):
    """Stability summary of an edge: a dict with

    ``max_real``: largest eigenvalue real part (1/s) of the most stable equilibrium
    (inf if there is no equilibrium), ``equilibrium``: its (e1, e2, r), ``n_equilibria``,
    ``n_stable``.
    """
    eq = edge_equilibria(speed_i, speed_j, omega, c1, c2)
    best, best_eq, n_stable = np.inf, None, 0
    for e1, e2, r in eq:
        lam = np.linalg.eigvals(edge_jacobian(e1, e2, r, speed_i, speed_j, c1, c2))
        worst = float(np.max(lam.real))
        n_stable += worst < 0
        if worst < best:
            best, best_eq = worst, (float(e1), float(e2), float(r))
    return {"max_real": best, "equilibrium": best_eq, "n_equilibria": int(len(eq)), "n_stable": int(n_stable)}
