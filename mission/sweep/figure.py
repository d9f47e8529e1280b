"""The sweep's figure: converged fraction over (C1, C2), the certificate's stability boundary
on top, the paper's (1, 2) marked."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a screen
import matplotlib.patheffects as pe  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mission.analysis.style import PALETTE, figure_style, save  # noqa: E402
from mission.sweep.aggregate import grid_of  # noqa: E402

# The paper's choice for Table 1, unstable for Case 1 (docs/guides/guidance.md, the findings).
PAPER_GAINS = (1.0, 2.0)
PAPER_COLOUR = PALETTE[5]  # vermillion: stands out on viridis's blues, greens and yellows
BOUNDARY_HALO = [pe.Stroke(linewidth=4.5, foreground="black"), pe.Normal()]  # white reads on yellow too
FIGURE_NAME = "sweep_converged.png"


def _edges(values: np.ndarray) -> np.ndarray:
    """Cell edges around grid points (one point: a unit-free +-10% cell)."""
    if values.size == 1:
        return np.array([values[0] * 0.9, values[0] * 1.1])
    mid = 0.5 * (values[1:] + values[:-1])
    return np.concatenate([[2 * values[0] - mid[0]], mid, [2 * values[-1] - mid[-1]]])


def write_sweep_figure(result: dict, out_dir, boundary=None) -> Path:
    """Write ``FIGURE_NAME`` into ``out_dir``. ``boundary``: optional (c1 (K,), c2 (L,), worst
    max Re(lambda) (L, K)) of the nominal scenario; its zero level is the certificate's boundary.
    Without it, the boundary drawn is where half of the sweep's scenes are certified."""
    with figure_style():
        return save(sweep_figure(result, boundary), Path(out_dir) / FIGURE_NAME)


def sweep_figure(result: dict, boundary=None):
    """The figure itself (see :func:`write_sweep_figure`); the legend sits under the axes."""
    c1, c2 = np.asarray(result["c1"]), np.asarray(result["c2"])
    conv = grid_of(result["cells"], "converged_fraction", c1.size, c2.size)
    fig, ax = plt.subplots(figsize=(7.0, 6.2))
    ax.grid(False)
    mesh = ax.pcolormesh(_edges(c1), _edges(c2), conv, cmap="viridis", vmin=0.0, vmax=1.0, shading="flat")
    fig.colorbar(mesh, ax=ax, label="fraction of scenes converged (1% band)")
    if boundary is not None:
        b1, b2, worst = boundary
        label = "certificate boundary (nominal scene: max Re λ = 0)"
        # no equilibrium (inf) is uncertified, no edges (-inf) certified: keep their sides
        finite = np.nan_to_num(np.asarray(worst, dtype=float), posinf=1.0, neginf=-1.0)
    else:
        b1, b2 = c1, c2
        finite = 0.5 - grid_of(result["cells"], "certified_fraction", c1.size, c2.size)
        label = "certificate boundary (half of the scenes certified)"
    if b1.size > 1 and b2.size > 1 and np.nanmin(finite) < 0 < np.nanmax(finite):
        cs = ax.contour(b1, b2, finite, levels=[0.0], colors="white", linewidths=2.0, linestyles="--")
        cs.set_path_effects(BOUNDARY_HALO)
        # contour sets carry no legend entry
        ax.plot([], [], color="white", ls="--", lw=2.0, path_effects=BOUNDARY_HALO, label=label)
    ax.plot(*PAPER_GAINS, marker="*", ms=18, color=PAPER_COLOUR, mec="black", mew=1.0, ls="none",
            label="the paper's (C1, C2) = (1, 2)")  # fmt: skip
    lo1, hi1 = _edges(c1)[[0, -1]]
    lo2, hi2 = _edges(c2)[[0, -1]]
    ax.set_xlim(min(lo1, PAPER_GAINS[0] - 0.1), max(hi1, PAPER_GAINS[0] + 0.1))
    ax.set_ylim(min(lo2, PAPER_GAINS[1] - 0.1), max(hi2, PAPER_GAINS[1] + 0.1))
    ax.set_xlabel("C1 (1/s)")
    ax.set_ylabel("C2 (1/s)")
    sc = result["scenes"]
    ax.set_title(
        f"{result['scenario']}: converged fraction over the gains\n{sc['flown']} perturbed scenes per cell, "
        f"{result['duration']:g} s each (±{result['perturbation']['spread_m']:g} m, "
        f"±{result['perturbation']['heading_spread_deg']:g}°)"
    )
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=1, frameon=False, facecolor="white")
    return fig
