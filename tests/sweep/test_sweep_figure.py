"""The gain-sweep heat map, checked on its artists: from a real (small) sweep of Case 1."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_hex  # noqa: E402

from mission.analysis.style import PALETTE, figure_style  # noqa: E402
from mission.scenario import load_scenario  # noqa: E402
from mission.sweep import SweepSettings, run_sweep  # noqa: E402
from mission.sweep.figure import PAPER_GAINS, sweep_figure, write_sweep_figure  # noqa: E402

CASE1 = Path(__file__).resolve().parents[2] / "config" / "case1.toml"


@pytest.fixture(scope="module")
def result():
    settings = SweepSettings(c1=(0.5, 1.0, 1.5), c2=(0.5, 1.0, 2.0), n_scenes=2, duration_s=20.0, dt_s=0.01, seed=5)
    return run_sweep(load_scenario(CASE1), settings)


def test_the_legend_sits_outside_the_heat_map_in_the_shared_palette(result, tmp_path):
    with figure_style():
        fig = sweep_figure(result)
        fig.canvas.draw()
    ax = fig.axes[0]
    legend = ax.get_legend()
    renderer = fig.canvas.get_renderer()
    assert not legend.get_window_extent(renderer).overlaps(ax.get_window_extent(renderer))
    assert min(t.get_fontsize() for t in legend.get_texts()) >= 9.0
    star = [line for line in ax.get_lines() if line.get_marker() == "*"][0]
    assert (star.get_xdata()[0], star.get_ydata()[0]) == PAPER_GAINS
    assert to_hex(star.get_color()) == to_hex(PALETTE[5])
    assert "(1/s)" in ax.get_xlabel() and "(1/s)" in ax.get_ylabel()
    plt.close(fig)
    path = write_sweep_figure(result, tmp_path)
    assert path.read_bytes()[:4] == b"\x89PNG"
