"""Judging a flown aircraft in wind from its flight log, by the batch simulator's rule
(docs/guides/wind.md#judging-convergence-in-wind, docs/reference/summary.md). Pure numpy.

The settle window is the simulator's: the last two orbit periods of the root leader, or the last
10% of the run if longer. In it: the ground distance to the target (min, max, RMS error), the
winding about the target in the orbit direction, and the worst lap-mean errors of distance and
turn rate, judged against the band (1% in steady wind, 5 / 10 / 15% with light / moderate /
severe turbulence).

One difference from the simulator, on purpose: every whole lap of the window is judged (the
simulator closes a lap when the next one starts, so the window's last lap is judged only when a
sample of the lap after it falls inside the run). A log has no sample past its end either way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

WINDING_PER_LAP = 0.9  # encircles: at least this many turns about the target per orbit period


@dataclass(frozen=True)
class WindTrace:
    """One aircraft's logged samples: vehicle time ``t`` (s, from its own start), ground
    position ``x``, ``y`` (m, ENU), turn rate ``u`` (rad/s, + left), ``airspeed`` (m/s) and the
    commanded ``bank`` (rad)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    u: np.ndarray
    airspeed: np.ndarray
    bank: np.ndarray


def settle_window(rate_expected: float | None, duration_s: float) -> tuple[float, float]:
    """(start, lap) of the settle window of a run of ``duration_s`` (the simulator's
    ``mission.sim.wind_setup.settle_window`` for one aircraft)."""
    rate = abs(rate_expected) if rate_expected is not None and math.isfinite(rate_expected) else 0.0
    lap = 2.0 * math.pi / rate if rate > 0 else duration_s
    length = min(max(2.0 * lap, 0.1 * duration_s), duration_s)
    return duration_s - length, min(lap, length)


def lap_errors(t, d, u, start: float, lap: float, radius: float, rate: float) -> tuple[float, float]:
    """The worst |lap mean distance / radius - 1| and |lap mean rate - rate| / |rate| over the
    whole laps after ``start`` (the part there is when there is no whole lap)."""
    k = np.floor((t - start) / lap).astype(int)
    whole = int(math.floor((t[-1] - start) / lap + 1e-6)) if t.size else 0
    laps = range(whole) if whole > 0 else [None]
    dist_dev, rate_dev = 0.0, 0.0
    for i in laps:
        m = np.ones(t.size, bool) if i is None else k == i
        if not np.any(m):
            continue
        dist_dev = max(dist_dev, abs(float(np.mean(d[m])) / radius - 1.0))
        rate_dev = max(rate_dev, abs(float(np.mean(u[m])) - rate) / abs(rate))
    return dist_dev, rate_dev


def winding(t, dx, dy) -> float:
    """Turns about the target over the samples (+ counter-clockwise)."""
    if t.size < 2:
        return 0.0
    step = np.diff(np.arctan2(dy, dx))
    return float(np.sum((step + np.pi) % (2.0 * np.pi) - np.pi)) / (2.0 * np.pi)


def wind_judgement(
    tr: WindTrace,
    target: tuple[float, float],
    radius_expected: float | None,
    rate_expected: float | None,
    duration_s: float,
    band: float,
) -> dict:
    """The wind keys of one aircraft's summary row and its ``converged`` by the wind rule
    (``t_window`` is the window's start, for ``t_converged``)."""
    nothing = {"converged": False, "encircles": False, "t_window": None}
    if radius_expected is None or rate_expected is None or not rate_expected or tr.t.size < 2:
        return nothing
    start, lap = settle_window(rate_expected, duration_s)
    m = tr.t >= start
    if np.count_nonzero(m) < 2:
        return nothing
    t = tr.t[m]
    dx, dy = tr.x[m] - target[0], tr.y[m] - target[1]
    d = np.hypot(dx, dy)
    laps = (t[-1] - start) / lap
    turns = math.copysign(1.0, rate_expected) * winding(t, dx, dy)
    encircles = bool(turns >= WINDING_PER_LAP * laps)
    dist_dev, rate_dev = lap_errors(t, d, tr.u[m], start, lap, radius_expected, rate_expected)
    return {
        "converged": bool(encircles and dist_dev <= band and rate_dev <= band),
        "t_window": start,
        "ground_distance_min": float(np.min(d)),
        "ground_distance_max": float(np.max(d)),
        "ground_distance_rms_error": float(np.sqrt(np.mean((d / radius_expected - 1.0) ** 2))),
        "lap_distance_error_max": dist_dev,
        "encircles": encircles,
        "airspeed_min": float(np.min(tr.airspeed[m])),
        "airspeed_max": float(np.max(tr.airspeed[m])),
        "bank_peak_deg": float(np.degrees(np.max(np.abs(tr.bank[m])))),
    }


def ground_speed(t, x, y, smooth_s: float = 1.0) -> np.ndarray:
    """Ground speed (m/s) from logged positions: centred differences over ``smooth_s`` (a 20 Hz
    log's centimetre positions over one tick would ripple by tenths of a m/s)."""
    t, x, y = (np.asarray(a, dtype=float) for a in (t, x, y))
    if t.size < 2:
        return np.full(t.size, math.nan)
    step = float(np.median(np.diff(t)))
    h = max(1, int(round(0.5 * smooth_s / max(step, 1e-6))))
    lo = np.maximum(np.arange(t.size) - h, 0)
    hi = np.minimum(np.arange(t.size) + h, t.size - 1)
    dt = np.where(t[hi] > t[lo], t[hi] - t[lo], math.nan)
    return np.hypot(x[hi] - x[lo], y[hi] - y[lo]) / dt
