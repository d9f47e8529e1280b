"""The turn-rate figure: one panel per aircraft (its command, its own limits, its expected rate),
so each limit is unmistakably that aircraft's and a damaged one's asymmetry shows at a glance."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D

from mission.analysis.direct_labels import label_line_ends, text_colour_kwargs
from mission.analysis.marks import first_sample, sample_at
from mission.analysis.style import NEUTRAL, aircraft_styles, encoding_handles, marker_kwargs

ROWS_PER_COLUMN = 8  # beyond eight aircraft the panels wrap into further columns
PANEL_HEIGHT_IN = 1.05
COLUMN_WIDTH_IN = 6.4


def turn_rate_figure(plan, t, u, t_conv, title_suffix=""):
    """Panels share the time axis. Limit lines carry ``gid`` ``limit-<id>-min``/``-max`` and a label
    naming the aircraft, the value and the bank it comes from."""
    sc = plan.scenario
    styles = aircraft_styles(plan)
    n = len(plan.vehicles)
    cols = max(1, math.ceil(n / ROWS_PER_COLUMN))
    rows = min(n, ROWS_PER_COLUMN)
    top_in, bottom_in = 1.25, 0.55  # room for the title and the key above, the time label below
    height = rows * PANEL_HEIGHT_IN + top_in + bottom_in
    fig, axes = plt.subplots(rows, cols, figsize=(COLUMN_WIDTH_IN * cols + 1.6, height), sharex=True, squeeze=False)
    fig.subplots_adjust(top=1 - top_in / height, bottom=bottom_in / height, hspace=0.55, wspace=0.45)
    for k, (vp, s) in enumerate(zip(plan.vehicles, styles)):
        ax = axes[k % rows, k // rows]
        spec = sc.vehicle(vp.id)
        _panel(ax, t, u[:, k], s, spec, vp.omega_root, t_conv[k])
    for k in range(n, rows * cols):
        axes[k % rows, k // rows].set_visible(False)
    for c in range(cols):
        axes[min(rows, n - c * rows) - 1, c].set_xlabel("time (s)")
        axes[min(rows, n - c * rows) - 1, c].tick_params(labelbottom=True)
    axes[0, 0].set_xlim(t[0], t[-1])
    fig.supylabel("turn-rate command u (rad/s, + = left)", x=0.02)
    fig.suptitle(f"{sc.name}: turn-rate commands and each aircraft's limits{title_suffix}", y=1 - 0.12 / height)
    key = [
        Line2D([], [], color=NEUTRAL, lw=1.4, label="solid: command u"),
        Line2D([], [], color=NEUTRAL, ls="--", lw=1.4, label="dashed: that aircraft's limits"),
        Line2D([], [], color=NEUTRAL, ls=":", lw=1.2, label="dotted: expected rate ω"),
        *encoding_handles(styles),
    ]
    fig.legend(handles=key, loc="upper center", bbox_to_anchor=(0.5, 1 - 0.42 / height), ncol=3, frameon=False)
    return fig


def _panel(ax, t, u, style, spec, omega, t_conv):
    u_min, u_max = spec.turn_rate_limits
    left, right = spec.bank_limits_deg
    ax.plot(t, u, color=style.colour, ls=style.linestyle, lw=1.4, zorder=3, gid=f"command-{style.id}")
    limits = (
        (u_max, "max", f"{left:.0f}° left bank"),
        (u_min, "min", f"{right:.0f}° right bank"),
    )
    for value, end, bank in limits:
        ax.axhline(value, color=style.colour, ls="--", lw=1.4, zorder=2, gid=f"limit-{style.id}-{end}",
                   label=f"aircraft {style.id} u_{end} = {value:+.3f} rad/s ({bank})")  # fmt: skip
    if omega is not None:
        ax.axhline(omega, color=NEUTRAL, ls=":", lw=1.0, zorder=1, gid=f"expected-{style.id}")
    start = first_sample(u)
    if start is not None:
        ax.plot(t[start], u[start], zorder=5, gid=f"start-{style.id}", **marker_kwargs(style, filled=True, size=8))
    if t_conv is not None:
        ax.plot(t_conv, sample_at(t, u, t_conv), zorder=5, gid=f"converged-{style.id}",
                **marker_kwargs(style, filled=False, size=8))  # fmt: skip
    finite = u[np.isfinite(u)]
    lo = min(u_min, float(finite.min()) if finite.size else u_min)
    hi = max(u_max, float(finite.max()) if finite.size else u_max)
    pad = 0.12 * (hi - lo)
    ax.set_ylim(lo - pad, hi + pad)
    ax.set_title(style.label + (f", converged {t_conv:.0f} s" if t_conv is not None else ", not converged"),
                 loc="left", fontsize=9.5, pad=3, weight="bold", **text_colour_kwargs(style.colour))  # fmt: skip
    label_line_ends(ax, [(u_max, f"{u_max:+.2f} ({left:.0f}° L)", style.colour),
                         (u_min, f"{u_min:+.2f} ({right:.0f}° R)", style.colour)])  # fmt: skip
