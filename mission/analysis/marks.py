"""What the figures mark, computed without drawing: which aircraft are damaged, where each one
started and converged on the figures' time base, and where direct labels go so they do not
collide. Pure numpy, no I/O."""

from __future__ import annotations

import math

import numpy as np

# An aircraft is "damaged" when its left/right turn authority differs from the fleet's usual one
# by more than this factor: a 35°/12° aileron (ratio 3.3) is, a 30°/29° rounding is not.
ASYMMETRY_TOLERANCE = 1.05


def asymmetry(bank_limits_deg) -> float:
    """log(left turn-rate authority / right): 0 when symmetric, independent of the airspeed."""
    left, right = bank_limits_deg
    return math.log(math.tan(math.radians(left)) / math.tan(math.radians(right)))


def damaged_ids(vehicles) -> set[int]:
    """Aircraft whose bank limits are asymmetric *and* unlike the fleet's (the median asymmetry).

    A fleet built asymmetric on purpose (the paper's Case 1: every vehicle [-8, +4] rad/s) has no
    damaged aircraft; one aircraft banking 35° left but 12° right among 30°/30° ones is.
    """
    a = {v.id: asymmetry(v.bank_limits_deg) for v in vehicles}
    if not a:
        return set()
    usual = float(np.median(list(a.values())))
    tol = math.log(ASYMMETRY_TOLERANCE)
    return {i for i, x in a.items() if abs(x) > tol and abs(x - usual) > tol}


def bank_label(bank_limits_deg) -> str:
    """'35°/12°' (left/right bank limits)."""
    left, right = bank_limits_deg
    return f"{left:.0f}°/{right:.0f}°"


def first_sample(values: np.ndarray) -> int | None:
    """Index of the first finite sample of one aircraft's column (a log may start late), or None."""
    idx = np.flatnonzero(np.isfinite(values))
    return int(idx[0]) if idx.size else None


def converged_times(plan, t: np.ndarray, x: np.ndarray, summary: dict | None) -> list[float | None]:
    """Per aircraft (plan order), when it entered the 1% band for good, on the figures' time base.

    The summary's ``t_converged`` counts from the aircraft's own first sample (its log's start),
    so it is shifted by the time of that sample here. None: not converged, or no summary."""
    rows = {r["id"]: r for r in (summary or {}).get("vehicles", [])}
    out: list[float | None] = []
    for k, vp in enumerate(plan.vehicles):
        row = rows.get(vp.id)
        start = first_sample(x[:, k])
        if row is None or not row.get("converged") or row.get("t_converged") is None or start is None:
            out.append(None)
            continue
        out.append(float(t[start]) + float(row["t_converged"]))
    return out


def sample_at(t: np.ndarray, values: np.ndarray, at: float) -> float:
    """``values`` at time ``at`` (linear, finite samples only): where a convergence marker goes."""
    ok = np.isfinite(values)
    return float(np.interp(at, t[ok], values[ok]))


def spread(positions, min_gap: float, lo: float = -math.inf, hi: float = math.inf) -> np.ndarray:
    """Move label positions apart so neighbours are at least ``min_gap`` apart, each as close to
    where it wants to be as that allows, order kept, inside [lo, hi] when there is room.

    Used for direct labels at the ends of horizontal lines (limits, expected radii), in display
    units so the gap is one line of text whatever the data range."""
    p = np.asarray(positions, dtype=float)
    if p.size == 0:
        return p
    order = np.argsort(p, kind="stable")
    want = p[order]
    # Shift into "gap-free" coordinates (subtract k*gap), take the running max, shift back: the
    # least upward push that gives every neighbour its gap; then centre the pushed clusters.
    shifted = want - min_gap * np.arange(want.size)
    placed = np.maximum.accumulate(shifted) + min_gap * np.arange(want.size)
    placed = _centre_clusters(want, placed, min_gap)
    if math.isfinite(hi) and placed[-1] > hi:
        placed -= placed[-1] - hi
    if math.isfinite(lo) and placed[0] < lo:
        placed += lo - placed[0]
    out = np.empty_like(placed)
    out[order] = placed
    return out


def _centre_clusters(want: np.ndarray, placed: np.ndarray, min_gap: float) -> np.ndarray:
    """Each run of labels packed at exactly ``min_gap`` is moved down so its mean matches the mean
    of where its labels wanted to be (pushing only up biases every label upward); the move stops
    at the cluster below, so the gaps stay."""
    out = placed.copy()
    start = 0
    for k in range(1, out.size + 1):
        if k == out.size or out[k] - out[k - 1] > min_gap + 1e-9:
            shift = min(0.0, float(np.mean(want[start:k]) - np.mean(out[start:k])))
            if start > 0:
                shift = max(shift, out[start - 1] + min_gap - out[start])
            out[start:k] += shift
            start = k
    return out


def orbit_label_angles(centre, radii, avoid, label_size, steps: int = 36) -> list[float | None]:
    """Where on its orbit each R_i label goes (rad, CCW from east; None: no orbit).

    Greedy, largest orbit first: the angle whose label box is farthest from the marks in ``avoid``
    (start and convergence markers, the target) and from the labels already placed. Distances are
    box distances, ``max(|dx|/width, |dy|/height)`` with ``label_size = (width, height)`` in data
    units: >= 1 between two labels means they do not overlap. Concentric orbits so get labels
    that neither stack nor hide a marker."""
    cx, cy = centre
    w, h = label_size
    angles = np.linspace(0.0, 2.0 * np.pi, steps, endpoint=False) + np.radians(40.0)
    # (x, y, half-width, half-height) that a label's centre must keep away from
    keep_off = [(float(px), float(py), 0.6 * w, 0.6 * h + 0.5 * h) for px, py in avoid]
    out: list[float | None] = [None] * len(radii)
    for k in sorted((i for i, r in enumerate(radii) if r), key=lambda i: -radii[i]):
        px, py = cx + radii[k] * np.cos(angles), cy + radii[k] * np.sin(angles)
        best = 0  # the 40° start when nothing is in the way: a stable layout
        if keep_off:
            ko = np.asarray(keep_off, dtype=float)
            dx = np.abs(px[:, None] - ko[None, :, 0]) / ko[None, :, 2]
            dy = np.abs(py[:, None] - ko[None, :, 1]) / ko[None, :, 3]
            best = int(np.argmax(np.maximum(dx, dy).min(axis=1)))  # the first of equals
        out[k] = float(angles[best])
        keep_off.append((float(px[best]), float(py[best]), w, h))
    return out
