"""The communication graph at t = 0: an arrow from each follower to its out-neighbour, each aircraft
in its own colour (leaders square, followers round, a damaged one marked)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import to_rgb
from matplotlib.lines import Line2D
from matplotlib.transforms import offset_copy

from mission.analysis.style import DAMAGED_MARKER, NEUTRAL, aircraft_handles, aircraft_styles, legend_beside


def graph_figure(plan):
    sc = plan.scenario
    styles = aircraft_styles(plan)
    pos = {v.id: v.position_m for v in sc.vehicles}
    fig, ax = plt.subplots(figsize=(7.0, 5.2))
    for v in plan.vehicles:
        if v.out_neighbour is not None:
            (x0, y0), (x1, y1) = pos[v.id], pos[v.out_neighbour]
            ax.annotate("", xy=(x1, y1), xytext=(x0, y0),
                        arrowprops=dict(arrowstyle="-|>", color="0.35", lw=1.3, shrinkA=12, shrinkB=12))  # fmt: skip
    for v, s in zip(plan.vehicles, styles):
        node = "s" if v.role == "leader" else "o"
        ax.plot(*pos[v.id], marker=node, ms=22, mfc=s.colour, mec="black", mew=1.2 if not s.damaged else 2.6,
                ls="none", zorder=3, gid=f"node-{s.id}")  # fmt: skip
        r, g, b = to_rgb(s.colour)
        ink = "black" if 0.2126 * r + 0.7152 * g + 0.0722 * b > 0.45 else "white"
        ax.text(*pos[v.id], str(v.id), ha="center", va="center", color=ink, weight="bold", zorder=4)
        if s.damaged:
            _damaged_badge(ax, pos, v)
    ax.plot(*sc.world.target_m, marker="+", ms=14, mew=2.2, color="black", ls="none")
    ax.set_aspect("equal", adjustable="datalim")
    ax.margins(0.18)
    ax.set_xlabel("east x (m)")
    ax.set_ylabel("north y (m)")
    ax.set_title(f"{sc.name}: communication graph at t = 0 ({sc.guidance.graph})")
    keys = [
        Line2D([], [], marker="s", ms=10, mfc="white", mec="black", ls="none", label="leader"),
        Line2D([], [], marker="o", ms=10, mfc="white", mec="black", ls="none", label="follower"),
        Line2D([], [], color="0.35", lw=1.3, marker=">", ms=6, label="follower → its out-neighbour"),
        Line2D([], [], marker="+", ms=12, mew=2.2, color="black", ls="none", label="target"),
    ]
    legend_beside(ax, aircraft_handles(styles) + keys, title="aircraft")
    return fig


def _damaged_badge(ax, pos, v):
    """An X and "damaged" beside the node, on the side away from its out-going arrow."""
    dx, dy = 1.0, 1.0
    if v.out_neighbour is not None:
        (x0, y0), (x1, y1) = pos[v.id], pos[v.out_neighbour]
        norm = max(1e-9, float(np.hypot(x1 - x0, y1 - y0)))
        dx, dy = -(x1 - x0) / norm, -(y1 - y0) / norm
    badge = offset_copy(ax.transData, fig=ax.figure, x=18 * dx, y=18 * dy, units="points")
    ax.plot(*pos[v.id], marker=DAMAGED_MARKER, ms=10, mfc=NEUTRAL, mec="black", ls="none", zorder=5, transform=badge)
    ax.annotate("damaged", pos[v.id], xytext=(30 * dx, 30 * dy), textcoords="offset points", fontsize=9,
                ha="left" if dx > 0.3 else "right" if dx < -0.3 else "center",
                va="bottom" if dy > 0.3 else "top" if dy < -0.3 else "center", color=NEUTRAL)  # fmt: skip
