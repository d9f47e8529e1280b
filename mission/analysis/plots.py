"""The paper's figures: trajectories, distance from target, turn-rate inputs, communication graph.

Inputs are plain arrays (time ``(K,)``, positions/commands ``(K, N)``, NaN where an aircraft has
no log yet), so the batch simulator and the swarm's flight logs draw the same figures. Colours,
markers and labels per aircraft come from :mod:`mission.analysis.style`; the summary (when
given) supplies when each aircraft converged.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.patheffects as pe
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D

from mission.analysis import wind_figures
from mission.analysis.direct_labels import label_line_ends, text_colour_kwargs
from mission.analysis.graph import graph_figure
from mission.analysis.marks import converged_times, first_sample, orbit_label_angles, sample_at
from mission.analysis.style import (
    aircraft_handles,
    aircraft_styles,
    encoding_handles,
    figure_style,
    judged_band,
    legend_below,
    marker_kwargs,
    save,
)
from mission.analysis.turn_rates import turn_rate_figure

# More orbit labels than this crowd the rings (concentric, tens of metres apart): beyond it each
# aircraft's R_i goes into its legend entry instead.
MAX_ORBIT_LABELS = 8
ORBIT_HALO = [pe.Stroke(linewidth=4.2, foreground="white"), pe.Normal()]


def write_figures(plan, t, x, y, u, out_dir, title_suffix="", summary=None, airspeed=None) -> list[Path]:
    """Write the four PNGs into ``out_dir``; return their paths. ``summary``: the run's summary
    JSON (``mission sim``/``swarm``/``report``), for the convergence markers. In wind the ground
    tracks carry the wind arrow, and two more: the distance per lap and, given ``airspeed``
    ``(K, N)``, airspeed against ground speed (:mod:`mission.analysis.wind_figures`)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    name = plan.scenario.name
    wind = plan.scenario.wind
    t, x, y, u = (np.asarray(a, dtype=float) for a in (t, x, y, u))
    t_conv = converged_times(plan, t, x, summary)
    with figure_style():
        tracks = trajectory_figure(plan, x, y, t, t_conv, title_suffix)
        if wind is not None:
            wind_figures.draw_wind_arrow(tracks.axes[0], wind)
        paths = [
            save(tracks, out_dir / f"{name}_trajectories.png"),
            save(distance_figure(plan, t, x, y, t_conv, title_suffix), out_dir / f"{name}_distance.png"),
            save(turn_rate_figure(plan, t, u, t_conv, title_suffix), out_dir / f"{name}_turn_rates.png"),
            save(graph_figure(plan), out_dir / f"{name}_graph.png"),
        ]
        if wind is not None:
            laps = wind_figures.lap_distance_figure(plan, t, x, y, title_suffix)
            paths.append(save(laps, out_dir / f"{name}_laps.png"))
            if airspeed is not None:
                speeds = wind_figures.speeds_figure(plan, t, x, y, np.asarray(airspeed, dtype=float), title_suffix)
                paths.append(save(speeds, out_dir / f"{name}_speeds.png"))
        return paths


def write_graph_figure(plan, path) -> Path:
    """The communication graph at t = 0 alone (one PNG at ``path``)."""
    with figure_style():
        return save(graph_figure(plan), Path(path))


def _converged_suffix(t_conv_by_id, sep=", ", radius_by_id=None):
    def suffix(style):
        at = t_conv_by_id.get(style.id)
        r = (radius_by_id or {}).get(style.id)
        orbit = f", R{style.id} = {r:.0f} m" if r else ""
        return f"{sep}converged {at:.0f} s{orbit}" if at is not None else f"{sep}not converged{orbit}"

    return suffix


def trajectory_figure(plan, x, y, t, t_conv, title_suffix=""):
    """Tracks (thin), expected orbits (dashed, on top, labelled R_i), start and convergence marks."""
    sc = plan.scenario
    styles = aircraft_styles(plan)
    tx, ty = sc.world.target_m
    fig, ax = plt.subplots(figsize=(7.0, 4.6))
    theta = np.linspace(0.0, 2.0 * np.pi, 361)
    for k, s in enumerate(styles):
        ax.plot(x[:, k], y[:, k], color=s.colour, ls=s.linestyle, lw=1.0, alpha=0.55, zorder=2, gid=f"track-{s.id}")
    marks = [(tx, ty)]
    for k, s in enumerate(styles):
        start = first_sample(x[:, k])
        if start is None:
            continue
        ax.plot(x[start, k], y[start, k], zorder=6, gid=f"start-{s.id}", **marker_kwargs(s, filled=True, size=10))
        ax.annotate(str(s.id), (x[start, k], y[start, k]), xytext=(7, 5), textcoords="offset points",
                    fontsize=10, weight="bold", zorder=7, **text_colour_kwargs(s.colour))  # fmt: skip
        marks.append((x[start, k], y[start, k]))
        if t_conv[k] is not None:
            cx, cy = sample_at(t, x[:, k], t_conv[k]), sample_at(t, y[:, k], t_conv[k])
            ax.plot(cx, cy, zorder=6, gid=f"converged-{s.id}", **marker_kwargs(s, filled=False, size=10))
            marks.append((cx, cy))
    radii = [vp.radius_expected for vp in plan.vehicles]
    direct = sum(1 for r in radii if r) <= MAX_ORBIT_LABELS
    for vp, s, angle in zip(plan.vehicles, styles, orbit_label_angles((tx, ty), radii, marks, _label_size(x, y))):
        if vp.radius_expected:
            r = vp.radius_expected
            ax.plot(tx + r * np.cos(theta), ty + r * np.sin(theta), color=s.colour, ls="--", lw=2.0,
                    zorder=4, path_effects=ORBIT_HALO, gid=f"orbit-{s.id}")  # fmt: skip
            if direct:
                _orbit_label(ax, tx, ty, r, angle, f"R{s.id} = {r:.0f} m", s.colour)
    ax.plot(tx, ty, marker="+", ms=14, mew=2.2, color="black", ls="none", zorder=5)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east x (m)")
    ax.set_ylabel("north y (m)")
    ax.set_title(f"{sc.name}: {len(styles)} aircraft round the target, {t[-1] - t[0]:.0f} s{title_suffix}")
    t_by_id = {s.id: tc for s, tc in zip(styles, t_conv)}
    target = Line2D([], [], marker="+", ms=12, mew=2.2, color="black", ls="none", label="target")
    legend_below(
        ax,
        aircraft_handles(styles, _converged_suffix(t_by_id, "\n", None if direct else dict(zip(t_by_id, radii)))),
        encoding_handles(styles, True, judged_band(sc)) + [target],
    )
    return fig


def _label_size(x, y):
    """An "R3 = 250 m" box in data units (the axes span the tracks, at equal aspect)."""
    span = max(float(np.nanmax(x) - np.nanmin(x)), float(np.nanmax(y) - np.nanmin(y)), 1.0)
    return 0.15 * span, 0.05 * span


def _orbit_label(ax, tx, ty, r, angle, text, colour):
    ax.text(tx + r * np.cos(angle), ty + r * np.sin(angle), text, ha="center", va="center", fontsize=9.5,
            zorder=8, bbox=dict(boxstyle="round,pad=0.2", fc="white", ec=colour, lw=1.0, alpha=0.9),
            **text_colour_kwargs(colour))  # fmt: skip


def distance_figure(plan, t, x, y, t_conv, title_suffix=""):
    """Distance from the target over time, each expected radius dashed and labelled at its end."""
    sc = plan.scenario
    styles = aircraft_styles(plan)
    tx, ty = sc.world.target_m
    r = np.hypot(x - tx, y - ty)
    fig, ax = plt.subplots(figsize=(8.0, 4.4))
    for k, (vp, s) in enumerate(zip(plan.vehicles, styles)):
        ax.plot(t, r[:, k], color=s.colour, ls=s.linestyle, lw=1.4, zorder=3, gid=f"track-{s.id}")
        if vp.radius_expected:
            ax.axhline(vp.radius_expected, color=s.colour, ls="--", lw=1.2, zorder=2, gid=f"orbit-{s.id}",
                       label=f"R{s.id} = {vp.radius_expected:.0f} m")  # fmt: skip
        start = first_sample(r[:, k])
        if start is not None:
            ax.plot(t[start], r[start, k], zorder=5, gid=f"start-{s.id}", **marker_kwargs(s, filled=True))
        if t_conv[k] is not None:
            ax.plot(t_conv[k], sample_at(t, r[:, k], t_conv[k]), zorder=5, gid=f"converged-{s.id}",
                    **marker_kwargs(s, filled=False))  # fmt: skip
    ax.set_xlim(t[0], t[-1])
    ax.set_ylim(0.0, max(1.0, float(np.nanmax(r))) * 1.05)
    label_line_ends(
        ax, [(vp.radius_expected, f"R{s.id} {vp.radius_expected:.0f} m", s.colour)
             for vp, s in zip(plan.vehicles, styles) if vp.radius_expected],
    )  # fmt: skip
    ax.set_xlabel("time (s)")
    ax.set_ylabel("distance from target (m)")
    ax.set_title(f"{sc.name}: distance from target{title_suffix}")
    t_by_id = {s.id: tc for s, tc in zip(styles, t_conv)}
    expected = Line2D([], [], color="#4D4D4D", ls="--", lw=1.2, label="dashed: its expected radius R_i")
    legend_below(
        ax,
        aircraft_handles(styles, _converged_suffix(t_by_id)),
        encoding_handles(styles, band=judged_band(sc)) + [expected],
        ncol=2,
    )
    return fig
