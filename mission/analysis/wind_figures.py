"""The figures of a run in wind (docs/guides/wind.md): the wind arrow on the ground tracks, the
distance to the target lap by lap, and airspeed against ground speed.

Inputs as :mod:`mission.analysis.plots` takes them (time ``(K,)``, ``(K, N)`` arrays, NaN where
an aircraft has no sample), so `mission sim`, `mission swarm` and `mission report` draw the same.
A lap is the root leader's orbit period ``2 pi / |omega_root|``, counted from the run's start;
the band is the one the summary judges by (1% steady, 5 / 10 / 15% with turbulence).
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D

from mission.analysis.style import aircraft_handles, aircraft_styles, legend_below, marker_kwargs
from mission.report.wind import ground_speed, settle_window
from mission.sim.problem import TURBULENCE_BAND

NEUTRAL = "#4D4D4D"  # what is not an aircraft: the wind, the band, the still-air diagonal


def wind_label(wind) -> str:
    return f"wind {wind.speed_mps:g} m/s from {wind.from_deg:03.0f}°" + (
        f", {wind.turbulence} turbulence" if wind.turbulence != "none" else ""
    )


def draw_wind_arrow(ax, wind) -> None:
    """An arrow in the upper-left corner pointing where the wind blows; the title gains its speed
    and the direction it comes from (METAR convention, as the scenario gives it), out of the
    tracks' way."""
    east, north = wind.velocity_enu
    speed = math.hypot(east, north)
    if speed <= 0.0:
        return
    dx, dy = 0.07 * east / speed, 0.07 * north / speed
    x0, y0 = 0.10, 0.80
    ax.annotate("", xy=(x0 + dx, y0 + dy), xytext=(x0 - dx, y0 - dy), xycoords="axes fraction",
                arrowprops=dict(arrowstyle="-|>", lw=2.2, color=NEUTRAL, mutation_scale=18), zorder=9,
                gid="wind-arrow")  # fmt: skip
    ax.set_title(f"{ax.get_title()}\n{wind_label(wind)}: the arrow shows where it blows")


def lap_means(t, d, lap_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lap-mean, lap-min, lap-max) of ``d`` per whole lap from ``t[0]`` (NaN samples left out)."""
    ok = np.isfinite(d)
    if lap_s <= 0 or not np.any(ok):
        return np.empty(0), np.empty(0), np.empty(0)
    k = np.floor((t[ok] - t[0]) / lap_s).astype(int)
    whole = int(math.floor((t[-1] - t[0]) / lap_s + 1e-6))
    out = [
        (np.mean(d[ok][k == i]), np.min(d[ok][k == i]), np.max(d[ok][k == i])) for i in range(whole) if np.any(k == i)
    ]
    return tuple(np.array(col) for col in zip(*out)) if out else (np.empty(0),) * 3  # type: ignore[return-value]


def lap_distance_figure(plan, t, x, y, title_suffix=""):
    """Each aircraft's mean distance to the target per lap, over its expected radius, the
    lap's least and greatest as a bar, and the band the summary judges by."""
    sc = plan.scenario
    styles = aircraft_styles(plan)
    tx, ty = sc.world.target_m
    band = TURBULENCE_BAND[sc.wind.turbulence]
    fig, ax = plt.subplots(figsize=(8.0, 4.4))
    laps_drawn = 0
    for k, (vp, s) in enumerate(zip(plan.vehicles, styles)):
        if not vp.radius_expected or not vp.omega_root:
            continue
        mean, lo, hi = lap_means(t, np.hypot(x[:, k] - tx, y[:, k] - ty), 2.0 * math.pi / abs(vp.omega_root))
        if mean.size == 0:
            continue
        r = vp.radius_expected
        lap = np.arange(1, mean.size + 1) + 0.06 * (k - 0.5 * (len(styles) - 1))  # side by side
        ax.errorbar(lap, mean / r, yerr=[(mean - lo) / r, (hi - mean) / r], color=s.colour, ls=s.linestyle,
                    lw=1.4, capsize=3, marker=s.marker, ms=6, mfc=s.colour, mec="black", mew=0.8,
                    gid=f"laps-{s.id}")  # fmt: skip
        laps_drawn = max(laps_drawn, mean.size)
    ax.axhspan(1.0 - band, 1.0 + band, color=NEUTRAL, alpha=0.12, lw=0, zorder=0)
    ax.axhline(1.0, color=NEUTRAL, ls="--", lw=1.0, zorder=1)
    ax.set_xlim(0.5, max(1, laps_drawn) + 0.5)
    ax.set_xlabel("lap (the root leader's orbit period)")
    ax.set_ylabel("distance to target / R_i\n(lap mean; bar: lap's least to greatest)")
    ax.set_title(f"{sc.name}: distance per lap, {wind_label(sc.wind)}{title_suffix}")
    shade = Line2D([], [], color=NEUTRAL, lw=6, alpha=0.25, label=f"band +-{100 * band:g}% (the summary's)")
    legend_below(ax, aircraft_handles(styles), [shade], ncol=2)
    return fig


def speeds_figure(plan, t, x, y, airspeed, title_suffix=""):
    """Airspeed against ground speed over each aircraft's settle window: the ground-frame law
    holds the ground speed (a vertical spread at the scenario's speed), the air law the airspeed
    (a horizontal one); the diagonal is still air."""
    sc = plan.scenario
    styles = aircraft_styles(plan)
    fig, ax = plt.subplots(figsize=(6.4, 5.0))
    span = float(t[-1] - t[0]) if t.size else 0.0
    lo, hi = math.inf, -math.inf
    for k, (vp, s) in enumerate(zip(plan.vehicles, styles)):
        start, _ = settle_window(vp.omega_root, span)
        m = (t - t[0] >= start) & np.isfinite(airspeed[:, k]) & np.isfinite(x[:, k])
        if np.count_nonzero(m) < 2:
            continue
        vg = ground_speed(t[m], x[m, k], y[m, k])
        va = airspeed[m, k]
        ax.plot(vg, va, ".", ms=2.0, color=s.colour, alpha=0.35, zorder=2, gid=f"speeds-{s.id}")
        v = sc.vehicle(vp.id).speed_mps
        ax.plot(v, v, zorder=4, **marker_kwargs(s, filled=False, size=9))
        lo, hi = min(lo, np.nanmin(vg), np.nanmin(va)), max(hi, np.nanmax(vg), np.nanmax(va))
    if math.isfinite(lo):
        ax.plot([lo, hi], [lo, hi], color=NEUTRAL, ls="--", lw=1.0, zorder=1)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("ground speed (m/s)")
    ax.set_ylabel("airspeed (m/s)")
    ax.set_title(f"{sc.name}: airspeed against ground speed\n{wind_label(sc.wind)}, settle window{title_suffix}")
    keys = [
        Line2D([], [], color=NEUTRAL, ls="--", lw=1.0, label="still air (airspeed = ground speed)"),
        Line2D([], [], marker="o", mfc="none", mec=NEUTRAL, ls="none", label="open mark: its scenario speed"),
    ]
    legend_below(ax, aircraft_handles(styles), keys, ncol=2)
    return fig
