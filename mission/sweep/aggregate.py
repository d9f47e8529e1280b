"""Per-cell figures from per-(gains, scene) results. Pure."""

import math

import numpy as np


def _num(value, digits=4):
    return None if value is None or not math.isfinite(value) else round(float(value), digits)


def cell_summary(c1: float, c2: float, results: list) -> dict:
    """One grid cell over its scenes: fraction converged, median and p95 settling time of the
    converged ones (s, null if none), fraction certified, worst edge max Re(lambda) over scenes
    (1/s; null when some scene has an edge without any equilibrium, or no edges at all)."""
    n = len(results)
    settle = np.array([r.settling_s for r in results if r.converged])
    worst = max((r.worst_max_real for r in results), default=-math.inf)
    return {
        "c1": _num(c1, 6),
        "c2": _num(c2, 6),
        "scenes": n,
        "converged_fraction": _num(sum(r.converged for r in results) / n if n else math.nan),
        "settling_median_s": _num(np.median(settle), 2) if settle.size else None,
        "settling_p95_s": _num(np.percentile(settle, 95), 2) if settle.size else None,
        "certified_fraction": _num(sum(r.certified for r in results) / n if n else math.nan),
        "worst_edge_max_real": _num(worst, 5),
        "no_equilibrium_fraction": _num(sum(math.isinf(r.worst_max_real) and r.worst_max_real > 0 for r in results) / n)
        if n
        else None,
    }


def grid_of(cells: list[dict], key: str, n1: int, n2: int) -> np.ndarray:
    """A cell field as an (n2, n1) array (rows: C2, columns: C1), nan where null."""
    values = [np.nan if c[key] is None else c[key] for c in cells]
    return np.array(values, dtype=float).reshape(n1, n2).T
