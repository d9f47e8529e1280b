"""One follower edge i -> j with the aircraft in it: the 3-state edge plus the roll response.

:mod:`mission.guidance.stability` linearises the edge as if the commanded turn rate were flown
at once. A real aircraft reaches a new turn rate only as fast as it can roll, so here the rate
actually flown, ``u``, lags the law's demand ``g`` by a first-order lag of time constant ``tau``
(the airframe's, see :mod:`mission.check.roll_lag`):

    e1' = omega - u
    e2' = (v_j sin(e1 - e2) + v_i sin e2) / r - u
    r'  = v_j cos(e1 - e2) - v_i cos e2
    u'  = (C1 e1 + C2 sin e2 - u) / tau.

The equilibria are the 3-state ones (``u = g = omega`` there); as ``tau -> 0`` three eigenvalues
tend to the 3-state ones and the fourth to ``-1/tau``. Everything is vectorised over a batch of
gain pairs, because the equilibria's geometry (Lemma 2's family) does not depend on the gains:
one pass over the family serves a whole grid, which is what makes the designer fast.

Besides the decay rate the certificate carries what flying needs:

- ``damping``: of the slowest oscillatory mode (1 when none oscillates): a lightly damped edge
  rings at every disturbance, and in wind it is forced right at its own frequency;
- ``demand_slope``: the law's demand per rad of heading and bearing error at the equilibrium,
  ``C1 + C2 |cos e2|``, so the margin check can ask that a disturbance stays inside the limits;
- ``forcing_gain``: in the air-frame law the neighbour's turn rate swings once per lap (a ground
  circle is an air-frame trochoid, docs/guides/wind.md); this is ``|u / omega_j|`` at ``|omega|``,
  how much of that swing the follower passes on (or amplifies).
"""

from dataclasses import dataclass

import numpy as np

from mission.guidance.stability import _GRID, lemma2_geometry


@dataclass(frozen=True)
class EdgeBatch:
    """Certificates of one edge under a batch of gains (arrays of shape (M,))."""

    decay: np.ndarray  # -max Re(lambda), 1/s (> 0: stable; -inf: no equilibrium)
    damping: np.ndarray  # zeta of the slowest oscillatory mode; 1.0 when none oscillates
    frequency: np.ndarray  # |Im lambda| of that mode, rad/s
    demand_slope: np.ndarray  # C1 + C2 |cos e2|, rad/s of demand per rad of error
    forcing_gain: np.ndarray  # |follower rate / neighbour rate| at the lap frequency
    e1: np.ndarray  # the equilibrium certified (the most stable one), rad; nan if none
    e2: np.ndarray
    r: np.ndarray  # m


def edge_batch(speed_i, speed_j, omega, c1, c2, tau_s=0.0, grid=_GRID) -> EdgeBatch:
    """Certify edge i -> j (speeds m/s, orbit rate ``omega`` rad/s) for every gain pair
    ``(c1[m], c2[m])`` with roll lag ``tau_s`` (0: today's 3-state model). ``grid``: points on
    Lemma 2's family searched for roots (each is then polished by Newton; the designer's grid
    search uses fewer)."""
    c1 = np.atleast_1d(np.asarray(c1, dtype=float))
    c2 = np.atleast_1d(np.asarray(c2, dtype=float))
    roots = _equilibria(speed_i, speed_j, omega, c1, c2, grid)
    m = c1.size
    out = {k: np.full(m, np.nan) for k in ("e1", "e2", "r", "frequency", "forcing_gain")}
    decay, damping = np.full(m, -np.inf), np.full(m, np.nan)
    if roots[0].size:
        idx, e1, e2, r = roots
        jac = lagged_jacobians(e1, e2, r, speed_i, speed_j, c1[idx], c2[idx], tau_s)
        lam = np.linalg.eigvals(jac)
        worst = lam.real.max(axis=1)
        # Per gain pair keep its most stable equilibrium (the convention of edge_stability).
        order = np.lexsort((worst, idx))
        first = order[np.r_[True, idx[order][1:] != idx[order][:-1]]]
        g = idx[first]
        decay[g] = -worst[first]
        slow = lam[first, np.argmax(lam[first].real, axis=1)]
        osc = np.abs(slow.imag) > 1e-9
        damping[g] = np.where(osc, -slow.real / np.abs(slow), 1.0)
        out["frequency"][g] = np.abs(slow.imag)
        out["e1"][g], out["e2"][g], out["r"][g] = e1[first], e2[first], r[first]
        out["forcing_gain"][g] = _forcing_gain(jac[first], abs(omega), tau_s)
    slope = c1 + c2 * np.abs(np.cos(out["e2"]))
    return EdgeBatch(decay, damping, out["frequency"], slope, out["forcing_gain"], out["e1"], out["e2"], out["r"])


def _equilibria(speed_i, speed_j, omega, c1, c2, n_grid):
    """All equilibria of every gain pair: (pair index, e1, e2, r), roots by secant on the grid."""
    grid = np.linspace(-np.pi, np.pi, n_grid, endpoint=False)
    e2g, rg = lemma2_geometry(grid, speed_i, speed_j, omega)
    f = np.multiply.outer(c1, grid)  # in place from here: the designer's grids are large
    f += np.multiply.outer(c2, np.sin(e2g))
    f -= omega
    above = f > 0
    cross = (above[:, :-1] != above[:, 1:]) | (f[:, :-1] == 0)
    # i on top of j: the bearing is undefined there (and e2 jumps), not an equilibrium
    cross &= np.minimum(rg[:-1], rg[1:]) >= 1e-9 * speed_j / abs(omega)
    pair, k = np.nonzero(cross)
    lo, hi, flo, fhi = grid[k], grid[k + 1], f[pair, k], f[pair, k + 1]
    root = np.where(fhi != flo, lo - flo * (hi - lo) / np.where(fhi != flo, fhi - flo, 1.0), lo)
    for _ in range(3):  # Newton polish on the exact residual, kept inside the bracket
        e2, _ = lemma2_geometry(root, speed_i, speed_j, omega)
        res = c1[pair] * root + c2[pair] * np.sin(e2) - omega
        h = 1e-7
        e2h, _ = lemma2_geometry(root + h, speed_i, speed_j, omega)
        slope = (c1[pair] * (root + h) + c2[pair] * np.sin(e2h) - omega - res) / h
        root = np.where(np.abs(slope) > 1e-12, root - res / np.where(np.abs(slope) > 1e-12, slope, 1.0), root)
        root = np.clip(root, lo, hi)
    e2, r = lemma2_geometry(root, speed_i, speed_j, omega)
    e2 = np.asarray(e2, dtype=float)
    ok = np.abs(c1[pair] * root + c2[pair] * np.sin(e2) - omega) < 1e-6 * (abs(omega) + c1[pair] + c2[pair])
    return pair[ok], root[ok], e2[ok], np.asarray(r, dtype=float)[ok]


def lagged_jacobians(e1, e2, r, speed_i, speed_j, c1, c2, tau_s):
    """(M, 4, 4) Jacobians of (e1, e2, r, u) at equilibria; (M, 3, 3), today's, when ``tau_s`` is 0."""
    vi, vj = speed_i, speed_j
    a = e1 - e2
    lat = vj * np.sin(a) + vi * np.sin(e2)
    geo = np.zeros((e1.size, 3, 3))
    geo[:, 1, 0] = vj * np.cos(a) / r
    geo[:, 1, 1] = (-vj * np.cos(a) + vi * np.cos(e2)) / r
    geo[:, 1, 2] = -lat / r**2
    geo[:, 2, 0] = -vj * np.sin(a)
    geo[:, 2, 1] = lat
    dg = np.stack([c1, c2 * np.cos(e2), np.zeros_like(c1)], axis=1)  # the law's gradient
    if tau_s <= 0.0:
        return geo - np.array([1.0, 1.0, 0.0])[None, :, None] * dg[:, None, :]
    jac = np.zeros((e1.size, 4, 4))
    jac[:, :3, :3] = geo
    jac[:, 0, 3] = jac[:, 1, 3] = -1.0  # e1' and e2' lose the rate flown
    jac[:, 3, :3] = dg / tau_s
    jac[:, 3, 3] = -1.0 / tau_s
    return jac


def _forcing_gain(jac, w, tau_s):
    """|u(jw)| per unit neighbour rate entering e1' (the lap forcing), through (jw - A)^-1 B."""
    n = jac.shape[1]
    b = np.zeros(n)
    b[0] = 1.0
    # Output: the rate the follower flies (the lag state; the demand itself without a lag).
    resolvent = 1j * w * np.eye(n)[None] - jac
    try:
        x = np.linalg.solve(resolvent, np.broadcast_to(b, (jac.shape[0], n))[..., None])[..., 0]
    except np.linalg.LinAlgError:
        return np.full(jac.shape[0], np.inf)
    if tau_s > 0.0:
        return np.abs(x[:, 3])
    return np.abs(-jac[:, 0, 0] * x[:, 0] - jac[:, 0, 1] * x[:, 1])  # g = C1 e1 + C2 cos(e2) e2
