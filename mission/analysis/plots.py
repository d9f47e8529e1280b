"""The paper's figures: trajectories, distance from target, turn-rate inputs, communication graph.

Inputs are plain arrays (time ``(K,)``, positions/commands ``(K, N)``), so the batch simulator
and the swarm's flight logs draw the same figures. Leaders blue, followers orange (as the paper).
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a screen
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

LEADER_COLOUR = "tab:blue"
# Leaders in blues, followers in warm colours (as the paper), each vehicle distinguishable.
LEADER_SHADES = ["tab:blue", "navy", "tab:cyan", "slateblue"]
FOLLOWER_SHADES = [
    "tab:orange",
    "tab:red",
    "tab:brown",
    "goldenrod",
    "tab:pink",
    "darkorange",
    "firebrick",
    "peru",
    "orchid",
    "olive",
]


def _colours(plan):
    out, nl, nf = [], 0, 0
    for v in plan.vehicles:
        if v.role == "leader":
            out.append(LEADER_SHADES[nl % len(LEADER_SHADES)])
            nl += 1
        else:
            out.append(FOLLOWER_SHADES[nf % len(FOLLOWER_SHADES)])
            nf += 1
    return out


def write_figures(plan, t, x, y, u, out_dir, title_suffix="") -> list[Path]:
    """Write the four PNGs into ``out_dir``; return their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    sc = plan.scenario
    name = sc.name
    colours = _colours(plan)
    labels = [f"{v.id} ({'L' if v.role == 'leader' else 'F'})" for v in plan.vehicles]
    tx, ty = sc.world.target_m
    paths = []

    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    for k, v in enumerate(plan.vehicles):
        ax.plot(x[:, k], y[:, k], color=colours[k], lw=1.0, label=labels[k])
        ax.plot(x[0, k], y[0, k], "o", color=colours[k], ms=4)
        if v.radius_expected:
            th = np.linspace(0, 2 * np.pi, 361)
            ax.plot(
                tx + v.radius_expected * np.cos(th),
                ty + v.radius_expected * np.sin(th),
                ls=":",
                color=colours[k],
                lw=0.8,
            )
    ax.plot(tx, ty, "k*", ms=12, label="target")
    ax.set_aspect("equal")
    ax.set_xlabel("east x (m)")
    ax.set_ylabel("north y (m)")
    ax.set_title(f"{name}: trajectories (dotted: expected orbits){title_suffix}")
    ax.legend(fontsize=7, loc="best")
    paths.append(_save(fig, out_dir / f"{name}_trajectories.png"))

    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    r = np.hypot(x - tx, y - ty)
    for k, v in enumerate(plan.vehicles):
        ax.plot(t, r[:, k], color=colours[k], lw=1.0, label=labels[k])
        if v.radius_expected:
            ax.axhline(v.radius_expected, color=colours[k], ls=":", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("distance from target (m)")
    ax.set_title(f"{name}: distance from target (dotted: v_i/|omega_root|){title_suffix}")
    ax.legend(fontsize=7, loc="upper right")
    paths.append(_save(fig, out_dir / f"{name}_distance.png"))

    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    for k in range(len(plan.vehicles)):
        ax.plot(t, u[:, k], color=colours[k], lw=0.9, label=labels[k])
    limits = sorted({lim for s in sc.vehicles for lim in s.turn_rate_limits})
    for lim in limits:
        ax.axhline(lim, color="red", ls="--", lw=0.8)
    span = max(limits) - min(limits)
    ax.set_ylim(min(limits) - 0.08 * span, max(limits) + 0.08 * span)
    ax.text(t[-1], max(limits), " u_max", color="red", va="bottom", ha="right", fontsize=7)
    ax.text(t[-1], min(limits), " u_min", color="red", va="top", ha="right", fontsize=7)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("turn rate u (rad/s, + left)")
    ax.set_title(f"{name}: turn-rate inputs (dashed: limits){title_suffix}")
    ax.legend(fontsize=7, loc="upper right")
    paths.append(_save(fig, out_dir / f"{name}_turn_rates.png"))

    paths.append(write_graph_figure(plan, out_dir / f"{name}_graph.png"))
    return paths


def write_graph_figure(plan, path) -> Path:
    """Communication graph at t = 0: arrows i -> out-neighbour, leaders blue, followers orange."""
    sc = plan.scenario
    pos = {v.id: v.position_m for v in sc.vehicles}
    fig, ax = plt.subplots(figsize=(5.5, 5.0))
    for v in plan.vehicles:
        if v.out_neighbour is not None:
            (x0, y0), (x1, y1) = pos[v.id], pos[v.out_neighbour]
            ax.annotate(
                "",
                xy=(x1, y1),
                xytext=(x0, y0),
                arrowprops=dict(arrowstyle="-|>", color="0.3", lw=1.2, shrinkA=9, shrinkB=9),
            )
    for v in plan.vehicles:
        colour = LEADER_COLOUR if v.role == "leader" else "tab:orange"
        ax.scatter(*pos[v.id], s=380, color=colour, zorder=3, edgecolors="k")
        ax.text(*pos[v.id], str(v.id), ha="center", va="center", color="white", weight="bold", zorder=4)
    ax.plot(*sc.world.target_m, "k*", ms=10)
    ax.set_aspect("equal")
    ax.margins(0.15)
    ax.set_xlabel("east x (m)")
    ax.set_ylabel("north y (m)")
    ax.set_title(f"{sc.name}: communication graph ({sc.guidance.graph})")
    return _save(fig, Path(path))


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
