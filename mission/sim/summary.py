"""The summary JSON of SPEC §5, computed from a run; shared by `mission sim` and `mission swarm`."""

import math

import numpy as np

from mission.plan import Plan


def _num(value, digits=4):
    if value is None:
        return None
    value = float(value)
    return None if not math.isfinite(value) else round(value, digits)


def vehicle_summary(vp, radius_final, turn_rate_final, converged, t_converged, saturated_s) -> dict:
    return {
        "id": vp.id,
        "role": vp.role,
        "out_neighbour": vp.out_neighbour,
        "root_leader": vp.root_leader,
        "radius_final": _num(radius_final),
        "radius_expected": _num(vp.radius_expected),
        "turn_rate_final": _num(turn_rate_final),
        "turn_rate_expected": _num(vp.omega_root),
        "converged": bool(converged),
        "t_converged": _num(t_converged, 2),
        "saturated_s": _num(saturated_s, 2),
    }


def summarise_batch(plan: Plan, result, offset: int = 0, backend: str = "batch") -> dict:
    """Summary of scenario ``plan`` whose vehicles sit at ``offset`` in a batch result."""
    n = len(plan.vehicles)
    sl = slice(offset, offset + n)
    conv_all, tconv_all = result.convergence()
    conv, tconv = conv_all[sl], tconv_all[sl]
    radius, rate, sat = result.radius[sl], result.turn_rate[sl], result.saturated_s[sl]
    vehicles = [
        vehicle_summary(vp, radius[k], rate[k], conv[k], tconv[k], sat[k]) for k, vp in enumerate(plan.vehicles)
    ]
    return {
        "scenario": plan.scenario.name,
        "backend": backend,
        "duration": _num(result.duration_s, 3),
        "converged": bool(np.all(conv)),
        "gains": {"c1": plan.c1, "c2": plan.c2, "source": plan.gains_source},
        "vehicles": vehicles,
    }


def convergence_from_trace(t, radius, turn_rate, radius_expected, rate_expected, band=0.01):
    """SPEC §5 convergence from sampled traces ``(K,)`` of one vehicle (e.g. a flight log).

    Returns (converged, t_converged or None): in band over the whole last 10% of the run, and
    the first sample after the last one out of band.
    """
    t = np.asarray(t, dtype=float)
    if t.size == 0 or radius_expected is None or rate_expected is None:
        return False, None
    inband = (np.abs(np.asarray(radius) - radius_expected) <= band * radius_expected) & (
        np.abs(np.asarray(turn_rate) - rate_expected) <= band * abs(rate_expected)
    )
    out = np.flatnonzero(~inband)
    t_end = t[-1]
    t_start = t[0]
    if out.size == 0:
        return True, float(t_start)
    last_out = t[out[-1]]
    converged = bool(last_out < t_start + 0.9 * (t_end - t_start) and out[-1] + 1 < t.size)
    return converged, (float(t[out[-1] + 1]) if converged else None)


# Flight logs are judged on trailing means over this many vehicle seconds: a 20 Hz loop makes the
# measured rate ripple tick to tick (course from GLOBAL_POSITION_INT's cm/s velocities), and a
# JSBSim aircraft's own inner loops wobble its turn rate by ~1-2% with a ~6 s period while its
# radius holds within 0.1%. The batch simulator has neither, so its traces are judged raw.
RATE_WINDOW_S = 5.0


def trailing_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving average over ``window`` samples (partial windows at the start), so the last
    samples — the ones convergence is judged on — are averaged over a full window too."""
    if window <= 1 or values.size == 0:
        return values
    c = np.cumsum(np.insert(values.astype(float), 0, 0.0))
    k = np.arange(1, values.size + 1)
    lo = np.maximum(0, k - window)
    return (c[k] - c[lo]) / (k - lo)


def rate_window(t: np.ndarray) -> int:
    """How many samples of trace ``t`` (vehicle seconds) span :data:`RATE_WINDOW_S`."""
    step = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    return max(1, int(round(RATE_WINDOW_S / max(1e-3, step))))


def convergence_from_log(t, radius, turn_rate, radius_expected, rate_expected):
    """:func:`convergence_from_trace` of a logged trace, judged on its trailing means over
    :data:`RATE_WINDOW_S` (see there why)."""
    t = np.asarray(t, dtype=float)
    window = rate_window(t)
    return convergence_from_trace(
        t,
        trailing_mean(np.asarray(radius, dtype=float), window),
        trailing_mean(np.asarray(turn_rate, dtype=float), window),
        radius_expected,
        rate_expected,
    )
