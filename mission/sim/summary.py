"""The summary JSON of docs/reference/summary.md, computed from a run; shared by `mission sim` and `mission swarm`."""

import math

import numpy as np

from mission.plan import Plan
from mission.sim.problem import TURBULENCE_BAND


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
    wind = plan.scenario.wind
    if wind is not None and getattr(result, "wind_books", None) is not None:
        band = TURBULENCE_BAND[wind.turbulence]
        for k, v in enumerate(vehicles):
            v.update(wind_vehicle_summary(result, offset + k, plan.vehicles[k], band))
            if v["converged"] and v["t_converged"] is None:  # judged on the settle window: from its start
                v["t_converged"] = _num(result.wind_window.start[offset + k], 2)
        conv = [v["converged"] for v in vehicles]
    out = {
        "scenario": plan.scenario.name,
        "backend": backend,
        "duration": _num(result.duration_s, 3),
        "converged": bool(np.all(conv)),
        "gains": plan.gains_summary(),
        "vehicles": vehicles,
    }
    if wind is not None:
        out["wind"] = {
            "speed": wind.speed_mps,
            "from_deg": wind.from_deg,
            "design_speed": wind.design_speed_mps,
            "turbulence": wind.turbulence,
            "seed": wind.seed,
            "mode": plan.scenario.guidance.wind_mode,
            "band": TURBULENCE_BAND[wind.turbulence],
        }
    return out


def wind_statistics(result, i: int) -> dict:
    """Settle-window figures of flat vehicle ``i`` (see mission.sim.wind_setup): distances, the
    laps it circled in the orbit direction, the worst lap-mean errors, airspeed, peak bank."""
    b, w = result.wind_books, result.wind_window
    laps = (result.duration_s - w.start[i]) / w.lap[i]
    lap_dev, rate_dev = b.lap_dev[i], b.lap_rate_dev[i]
    if lap_dev < 0 and b.lap_n[i] > 0:  # no whole lap in the window: judge the part there is
        lap_dev = abs(b.lap_sum[i] / b.lap_n[i] / w.radius[i] - 1.0)
        rate_dev = abs(b.lap_rate[i] / b.lap_n[i] - w.rate[i]) / abs(w.rate[i])
    sense = math.copysign(1.0, w.rate[i]) if np.isfinite(w.rate[i]) else 1.0
    return {
        "d_min": b.d_min[i],
        "d_max": b.d_max[i],
        "rms": math.sqrt(b.e2_sum[i] / b.n_samples[i]) if b.n_samples[i] else math.nan,
        "winding": sense * b.sweep[i] / (2.0 * math.pi),
        "laps": laps,
        "lap_dev": lap_dev,
        "rate_dev": rate_dev,
        "va_min": b.va_min[i],
        "va_max": b.va_max[i],
        "bank_peak_deg": math.degrees(math.atan(b.bank_peak[i])),
        "airspeed_saturated_s": b.airspeed_sat_s[i],
    }


def wind_vehicle_summary(result, i: int, vp, band: float) -> dict:
    """The wind keys of one vehicle's summary and its convergence in wind: it encircles the
    target (winding >= 0.9 per lap, in the orbit direction) and its lap-mean distance and rate
    are within ``band`` (1% steady, 5/10/15% light/moderate/severe turbulence)."""
    st = wind_statistics(result, i)
    encircles = bool(st["winding"] >= 0.9 * st["laps"])
    converged = bool(encircles and st["lap_dev"] <= band and st["rate_dev"] <= band)
    return {
        "converged": converged,
        "ground_distance_min": _num(st["d_min"], 2),
        "ground_distance_max": _num(st["d_max"], 2),
        "ground_distance_rms_error": _num(st["rms"], 5),
        "lap_distance_error_max": _num(st["lap_dev"], 5),
        "encircles": encircles,
        "airspeed_min": _num(st["va_min"], 2),
        "airspeed_max": _num(st["va_max"], 2),
        "airspeed_saturated_s": _num(st["airspeed_saturated_s"], 2),
        "bank_peak_deg": _num(st["bank_peak_deg"], 2),
    }


def convergence_from_trace(t, radius, turn_rate, radius_expected, rate_expected, band=0.01):
    """docs/reference/summary.md convergence from sampled traces ``(K,)`` of one vehicle (e.g. a flight log).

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
