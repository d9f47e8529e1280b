"""The wind figures, checked on their artists, from a real batch run of config/wind.toml (6.5 m/s
from 250 deg, light turbulence, ground mode): the wind arrow points where the wind blows, the
distance per lap settles into the band, and airspeed swings against a held ground speed."""

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_hex  # noqa: E402

from mission.analysis import wind_figures  # noqa: E402
from mission.analysis.plots import trajectory_figure, write_figures  # noqa: E402
from mission.analysis.style import aircraft_styles, figure_style  # noqa: E402
from mission.plan import build_plan  # noqa: E402
from mission.scenario import load_scenario  # noqa: E402
from mission.sim.run import simulate  # noqa: E402
from tests.conftest import CONFIG  # noqa: E402

DURATION_S = 450.0


@pytest.fixture(scope="module")
def flown():
    plan = build_plan(load_scenario(CONFIG / "wind.toml"))
    summary, result = simulate(plan, DURATION_S, 0.05, engine="numpy", traces=True)
    return plan, summary, result


def test_the_wind_arrow_points_where_the_wind_blows(flown):
    plan, summary, r = flown
    with figure_style():
        fig = trajectory_figure(plan, r.trace_x, r.trace_y, r.trace_t, [None] * len(plan.vehicles))
        wind_figures.draw_wind_arrow(fig.axes[0], plan.scenario.wind)
        arrow = next(a for a in fig.axes[0].texts if a.get_gid() == "wind-arrow")
        (x1, y1), (x0, y0) = arrow.xy, arrow.xyann
        # From 250 deg (WSW) it blows towards 070: east-north-east.
        assert math.degrees(math.atan2(x1 - x0, y1 - y0)) % 360 == pytest.approx(70.0, abs=0.5)
        assert "wind 6.5 m/s from 250°, light turbulence" in fig.axes[0].get_title()
        plt.close(fig)


def test_the_distance_per_lap_settles_into_the_band_in_each_aircrafts_colour(flown):
    plan, summary, r = flown
    with figure_style():
        fig = wind_figures.lap_distance_figure(plan, r.trace_t, r.trace_x, r.trace_y)
        ax = fig.axes[0]
        colour = {s.id: s.colour for s in aircraft_styles(plan)}
        for vp in plan.vehicles:
            line = next(c for c in ax.containers if c.get_label() and c.lines[0].get_gid() == f"laps-{vp.id}")
            means = line.lines[0].get_ydata()
            assert to_hex(line.lines[0].get_color()) == to_hex(colour[vp.id])
            assert abs(means[-1] - 1.0) <= 0.05, (vp.id, means)  # the last lap in light turbulence's band
        plt.close(fig)


def test_lap_means_of_a_known_trace():
    t = np.arange(0.0, 30.0, 0.5)
    d = np.where(t < 10.0, 2.0, 1.0)  # laps of 10 s: 2, then 1 and 1; no partial lap after 30 s
    mean, lo, hi = wind_figures.lap_means(t, d, 10.0)
    assert mean.tolist() == [2.0, 1.0] and lo.tolist() == [2.0, 1.0] and hi.tolist() == [2.0, 1.0]


def test_airspeed_swings_against_a_held_ground_speed_and_every_figure_is_written(flown, tmp_path):
    plan, summary, r = flown
    paths = write_figures(plan, r.trace_t, r.trace_x, r.trace_y, r.trace_u, tmp_path, summary=summary,
                          airspeed=r.trace_airspeed)  # fmt: skip
    assert {p.name for p in paths} >= {"wind_trajectories.png", "wind_laps.png", "wind_speeds.png"}
    assert all(p.stat().st_size > 10_000 for p in paths)
    with figure_style():
        fig = wind_figures.speeds_figure(plan, r.trace_t, r.trace_x, r.trace_y, r.trace_airspeed)
        for vp in plan.vehicles:
            cloud = next(ln for ln in fig.axes[0].get_lines() if ln.get_gid() == f"speeds-{vp.id}")
            vg, va = cloud.get_xdata(), cloud.get_ydata()
            v = plan.scenario.vehicle(vp.id).speed_mps
            # ground mode: the ground speed held near `speed`, the airspeed swinging about v -+ w
            assert np.nanmax(np.abs(vg - v)) < 0.1 * v, vp.id
            assert np.nanmax(va) - np.nanmin(va) > 8.0, vp.id
        plt.close(fig)
