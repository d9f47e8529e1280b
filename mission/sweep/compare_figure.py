"""The comparison's figure: each follower's settle time over the perturbed scenes, uniform pair
beside designed gains; scenes in which a follower never converged are counted above the axes."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a screen
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mission.analysis.style import PALETTE, figure_style, legend_beside, save  # noqa: E402

FIGURE_NAME = "sweep_settle_per_follower.png"
ARMS = (("uniform", PALETTE[0], "uniform pair"), ("designed", PALETTE[1], "designed per edge"))


def write_compare_figure(result: dict, out_dir) -> Path:
    with figure_style():
        return save(compare_figure(result), Path(out_dir) / FIGURE_NAME)


def compare_figure(result: dict):
    from matplotlib.patches import Patch

    ids = sorted({int(i) for arm, _, _ in ARMS for i in result[arm]["per_vehicle_t_converged"]})
    fig, ax = plt.subplots(figsize=(max(6.0, 1.1 * len(ids) + 3.0), 4.2))
    width = 0.36
    top = result["duration"]
    for a, (arm, colour, _) in enumerate(ARMS):
        per = result[arm]["per_vehicle_t_converged"]
        for k, vid in enumerate(ids):
            values = per.get(str(vid), [])
            settled = [v for v in values if v is not None]
            x = k + (a - 0.5) * width
            if settled:
                ax.boxplot(
                    settled,
                    positions=[x],
                    widths=width * 0.9,
                    patch_artist=True,
                    showfliers=True,
                    boxprops={"facecolor": colour, "alpha": 0.75},
                    medianprops={"color": "black"},
                    flierprops={"marker": ".", "markeredgecolor": colour},
                )
            missing = len(values) - len(settled)
            if missing:
                ax.annotate(f"{missing} x", (x, top), ha="center", va="bottom", color=colour, fontsize=8)
    ax.set_xticks(np.arange(len(ids)), [str(i) for i in ids])
    ax.set_xlim(-0.7, len(ids) - 0.3)
    ax.set_ylim(0, top * 1.08)
    ax.set_xlabel("follower id")
    ax.set_ylabel("t_converged (s, 1% band)")
    sc = result["scenes"]
    ax.set_title(f"{result['scenario']}: settle time per follower over {sc['flown']} perturbed scenes")
    handles = [Patch(facecolor=c, alpha=0.75, label=label) for _, c, label in ARMS]
    handles.append(Patch(facecolor="white", edgecolor="white", label="'n x' above: n scenes not converged"))
    legend_beside(ax, handles)
    return fig
