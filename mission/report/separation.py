"""Closest 3-D approach of any pair of aircraft, from tracks sampled on one shared clock."""

from __future__ import annotations

import math

import numpy as np


def resample(clock: np.ndarray, values: np.ndarray, grid: np.ndarray, max_gap: float) -> np.ndarray:
    """``values`` (K, D) sampled at increasing ``clock`` (K,) linearly interpolated onto ``grid``;
    NaN outside the samples and inside gaps longer than ``max_gap`` (nothing is invented there)."""
    out = np.full((grid.size, values.shape[1]), math.nan)
    if clock.size < 2:
        return out
    j = np.searchsorted(clock, grid, side="right")
    ok = (j > 0) & (j < clock.size)
    jj = np.clip(j, 1, clock.size - 1)
    ok &= (clock[jj] - clock[jj - 1]) <= max_gap
    w = (grid - clock[jj - 1]) / np.maximum(clock[jj] - clock[jj - 1], 1e-12)
    interp = values[jj - 1] + (values[jj] - values[jj - 1]) * w[:, None]
    out[ok] = interp[ok]
    # A sample exactly at the last time stamp is inside too.
    out[grid == clock[-1]] = values[-1]
    return out


def min_separation(ids, clocks, positions, step: float, max_gap: float):
    """(distance m, (id_a, id_b), shared-clock time) of the closest approach, or None.

    ``clocks[k]`` (K,) and ``positions[k]`` (K, 3) of aircraft ``ids[k]``; every pair is compared
    at the same instants of the shared clock, a grid of ``step`` over the span where at least
    two aircraft have samples."""
    spans = [(c[0], c[-1]) for c in clocks if c.size >= 2]
    if len(spans) < 2:
        return None
    lo = sorted(s[0] for s in spans)[1]
    hi = sorted((s[1] for s in spans), reverse=True)[1]
    if hi <= lo:
        return None
    grid = np.arange(lo, hi + step * 0.5, step)
    pos = np.stack([resample(c, p, grid, max_gap) for c, p in zip(clocks, positions, strict=True)], axis=1)
    n = len(ids)
    best = None
    chunk = max(1, 200_000 // max(1, n * n))  # bounded memory: (chunk, N, N, 3) at a time
    for s in range(0, grid.size, chunk):
        p = pos[s : s + chunk]
        diff = p[:, :, None, :] - p[:, None, :, :]
        dist = np.sqrt(np.sum(diff * diff, axis=-1))
        dist[:, np.arange(n), np.arange(n)] = math.nan
        if np.all(np.isnan(dist)):
            continue
        t, a, b = np.unravel_index(int(np.nanargmin(dist)), dist.shape)
        if best is None or dist[t, a, b] < best[0]:
            i, j = sorted((int(a), int(b)))
            best = (float(dist[t, i, j]), (ids[i], ids[j]), float(grid[s + t]))
    return best
