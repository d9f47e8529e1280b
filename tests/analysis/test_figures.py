"""The figures as a reviewer reads them, checked on their artists (not pixels), from a real
`mission sim` run of the built-in scenario (five aircraft, aircraft 3 with a damaged aileron)."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_hex  # noqa: E402
from matplotlib.legend import Legend  # noqa: E402

from mission.analysis.graph import graph_figure  # noqa: E402
from mission.analysis.marks import converged_times  # noqa: E402
from mission.analysis.plots import distance_figure, trajectory_figure, write_figures  # noqa: E402
from mission.analysis.style import PALETTE, aircraft_styles, distinct, figure_style  # noqa: E402
from mission.analysis.turn_rates import turn_rate_figure  # noqa: E402
from mission.plan import build_plan  # noqa: E402
from mission.scenario import load_scenario  # noqa: E402
from mission.sim.run import simulate  # noqa: E402

BUILTIN = Path(__file__).resolve().parents[2] / "mission" / "scenario" / "builtin.toml"
OKABE_ITO = ["#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442", "#000000"]


@pytest.fixture(scope="module")
def flown():
    plan = build_plan(load_scenario(BUILTIN))
    summary, result = simulate(plan, 600.0, 0.02, traces=True)
    assert summary["converged"]  # the figures below mark five convergences
    return plan, summary, result.trace_t, result.trace_x, result.trace_y, result.trace_u


@pytest.fixture(scope="module")
def figures(flown):
    plan, summary, t, x, y, u = flown
    t_conv = converged_times(plan, t, x, summary)
    with figure_style():
        figs = {
            "trajectories": trajectory_figure(plan, x, y, t, t_conv),
            "distance": distance_figure(plan, t, x, y, t_conv),
            "turn_rates": turn_rate_figure(plan, t, u, t_conv),
            "graph": graph_figure(plan),
        }
        for fig in figs.values():
            fig.canvas.draw()
    yield figs
    import matplotlib.pyplot as plt

    for fig in figs.values():
        plt.close(fig)


def _lines(fig, prefix):
    return {
        line.get_gid(): line for ax in fig.axes for line in ax.get_lines() if (line.get_gid() or "").startswith(prefix)
    }


def _colour(plan, vid):
    return {s.id: s.colour for s in aircraft_styles(plan)}[vid]


def test_the_palette_is_okabe_ito_in_order_and_every_aircraft_differs():
    assert [c.upper() for c in PALETTE] == OKABE_ITO and distinct(PALETTE)
    plan = build_plan(load_scenario(BUILTIN))
    styles = aircraft_styles(plan)
    assert distinct([s.colour for s in styles])


def test_beyond_eight_aircraft_linestyle_and_marker_tell_apart_those_sharing_a_colour():
    from mission.analysis import style

    seen = {(style.PALETTE[k % 8], str(style.LINESTYLES[(k // 8) % 4]), style.MARKERS[k // 8]) for k in range(32)}
    assert len(seen) == 32 and style.DAMAGED_MARKER not in style.MARKERS


def test_every_limit_line_has_its_aircrafts_colour_and_a_label(flown, figures):
    plan = flown[0]
    limits = _lines(figures["turn_rates"], "limit-")
    assert len(limits) == 2 * len(plan.vehicles)
    for vp in plan.vehicles:
        spec = plan.scenario.vehicle(vp.id)
        for end, value in zip(("min", "max"), spec.turn_rate_limits):
            line = limits[f"limit-{vp.id}-{end}"]
            assert to_hex(line.get_color()) == to_hex(_colour(plan, vp.id))
            assert np.allclose(line.get_ydata(), value)
            assert line.get_label().startswith(f"aircraft {vp.id} u_{end} = {value:+.3f} rad/s")
    # and each is labelled on the figure itself, at its end, in its colour
    texts = [t for ax in figures["turn_rates"].axes for t in ax.texts]
    for vp in plan.vehicles:
        u_min, u_max = plan.scenario.vehicle(vp.id).turn_rate_limits
        for value in (u_min, u_max):
            ours = [t for t in texts if t.get_text().startswith(f"{value:+.2f} (")]
            assert any(to_hex(t.get_color()) == to_hex(_colour(plan, vp.id)) for t in ours), (vp.id, value)


def test_legends_sit_outside_the_data_and_are_at_least_9_pt(figures):
    for name, fig in figures.items():
        legends = fig.legends + [a for ax in fig.axes for a in ax.get_children() if isinstance(a, Legend)]
        assert legends, name
        renderer = fig.canvas.get_renderer()
        for legend in legends:
            box = legend.get_window_extent(renderer)
            for ax in fig.axes:
                if ax.get_visible() and ax.get_label() != "<colorbar>":
                    assert not box.overlaps(ax.get_window_extent(renderer)), name
            assert min(t.get_fontsize() for t in legend.get_texts()) >= 9.0, name


def test_start_and_convergence_markers_per_aircraft_in_every_time_figure(flown, figures):
    plan, summary, t, x, y, u = flown
    tx, ty = plan.scenario.world.target_m
    for name in ("trajectories", "distance", "turn_rates"):
        starts, convs = _lines(figures[name], "start-"), _lines(figures[name], "converged-")
        for k, vp in enumerate(plan.vehicles):
            s = aircraft_styles(plan)[k]
            assert to_hex(starts[f"start-{vp.id}"].get_markerfacecolor()) == to_hex(s.colour), name
            marker = convs[f"converged-{vp.id}"]
            assert to_hex(marker.get_markeredgecolor()) == to_hex(s.colour), name
            assert marker.get_markerfacecolor() in ("white", "w") or to_hex(marker.get_markerfacecolor()) == "#ffffff"
    # where: the start is where the aircraft began; the convergence point is on its expected orbit
    starts, convs = _lines(figures["trajectories"], "start-"), _lines(figures["trajectories"], "converged-")
    for vp in plan.vehicles:
        assert np.allclose([starts[f"start-{vp.id}"].get_xdata()[0], starts[f"start-{vp.id}"].get_ydata()[0]],
                           plan.scenario.vehicle(vp.id).position_m)  # fmt: skip
        cx, cy = convs[f"converged-{vp.id}"].get_xdata()[0], convs[f"converged-{vp.id}"].get_ydata()[0]
        assert abs(np.hypot(cx - tx, cy - ty) - vp.radius_expected) <= 0.011 * vp.radius_expected


def test_the_damaged_aircraft_says_so_in_every_legend(flown, figures):
    for name, fig in figures.items():
        # per-aircraft legend entries, or (turn rates: one panel per aircraft) the panel titles
        legend = fig.axes[0].get_legend()
        labels = [t.get_text() for t in legend.get_texts()] if legend else [ax.get_title("left") for ax in fig.axes]
        ours = [s for s in labels if s.startswith("3 follower")]
        assert ours and "(damaged: 35°/12°)" in ours[0], name
        assert not any("damaged:" in s for s in labels if not s.startswith("3 ")), name
    assert _lines(figures["trajectories"], "start-")["start-3"].get_marker() == "X"


def test_expected_orbits_are_drawn_above_the_tracks_and_labelled(flown, figures):
    plan = flown[0]
    fig = figures["trajectories"]
    tracks, orbits = _lines(fig, "track-"), _lines(fig, "orbit-")
    texts = [t.get_text() for t in fig.axes[0].texts]
    for vp in plan.vehicles:
        orbit = orbits[f"orbit-{vp.id}"]
        assert orbit.get_zorder() > tracks[f"track-{vp.id}"].get_zorder()
        assert to_hex(orbit.get_color()) == to_hex(_colour(plan, vp.id)) and orbit.get_path_effects()
        assert f"R{vp.id} = {vp.radius_expected:.0f} m" in texts


def test_a_log_that_starts_late_still_gets_its_start_marker(flown, tmp_path):
    plan, summary, t, x, y, u = flown
    x, y, u = x.copy(), y.copy(), u.copy()
    for a in (x, y, u):
        a[:500, 1] = np.nan  # aircraft 2's log begins 10 s late, as a report's logs may
    t_conv = converged_times(plan, t, x, summary)
    with figure_style():
        fig = trajectory_figure(plan, x, y, t, t_conv)
    start = _lines(fig, "start-")["start-2"]
    assert np.allclose([start.get_xdata()[0], start.get_ydata()[0]], [x[500, 1], y[500, 1]])
    assert t_conv[1] == pytest.approx(t[500] + summary["vehicles"][1]["t_converged"])
    paths = write_figures(plan, t, x, y, u, tmp_path, summary=summary)
    assert [p.name for p in paths] == [f"builtin_{n}.png" for n in ("trajectories", "distance", "turn_rates", "graph")]
    assert all(p.read_bytes()[:4] == b"\x89PNG" for p in paths)


def _ring_scenario(n: int) -> str:
    """``n`` aircraft on a ring round the target, one leader, aircraft n with a damaged aileron."""
    head = (
        'schema = 1\nname = "ring"\n[world]\ntarget = [0.0, 0.0]\norigin = { lat = 47.397742, lon = 8.545594, alt = 488.0 }\n[guidance]\ngraph = "nearest-connected"\n'
        "rate_hz = 20.0\n[sim]\nduration = 30.0\ndt = 0.01\n[defaults]\nbank_limits_deg = [30.0, 30.0]\n"
        "altitude = 120.0\n"
    )
    body = []
    for k in range(1, n + 1):
        angle = 2 * np.pi * k / n
        role = 'role = "leader"\norbit_radius = 300.0\n' if k == 1 else 'role = "follower"\n'
        damaged = "bank_limits_deg = [35.0, 12.0]\n" if k == n else ""
        body.append(
            f"[[vehicle]]\nid = {k}\n{role}position = [{400 * np.cos(angle):.1f}, {400 * np.sin(angle):.1f}]\n"
            f"course_deg = {(90 * k) % 360}\nspeed = {25 + k % 7}\n{damaged}"
        )
    return head + "\n".join(body)


def test_beyond_eight_aircraft_the_figures_wrap_and_still_label_every_limit(tmp_path):
    from mission.scenario import scenario_from_toml

    plan = build_plan(scenario_from_toml(_ring_scenario(12), "ring.toml"))
    summary, result = simulate(plan, 30.0, 0.02, traces=True)
    t, x, u = result.trace_t, result.trace_x, result.trace_u
    t_conv = converged_times(plan, t, x, summary)
    with figure_style():
        fig = turn_rate_figure(plan, t, u, t_conv)
        fig.canvas.draw()
    limits = _lines(fig, "limit-")
    assert len(limits) == 24 and all(not line.get_label().startswith("_") for line in limits.values())
    styles = aircraft_styles(plan)
    assert len({(s.colour, str(s.linestyle), s.marker) for s in styles}) == 12
    assert [s.id for s in styles if s.damaged] == [12] and styles[-1].marker == "X"
    box = fig.legends[0].get_window_extent()
    assert not any(box.overlaps(ax.get_window_extent()) for ax in fig.axes if ax.get_visible())
    paths = write_figures(plan, t, x, result.trace_y, u, tmp_path, summary=summary)
    assert len(paths) == 4
