"""The page's window onto the map (``static/viewport.js``), pure JS run under node: fit, zoom
about the pointer, pan, what is outside, the scale bar."""

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from mission.monitor import __file__ as monitor_init

VIEWPORT_JS = Path(monitor_init).parent / "static" / "viewport.js"
NODE = shutil.which("node")
pytestmark = pytest.mark.integration  # each test starts a node process


def run_js(body: str):
    """Evaluate ``body`` (an expression using ``V``, the Viewport module) under node; its JSON value."""
    if NODE is None:
        pytest.skip("node is not installed")
    script = f"const V = require({json.dumps(str(VIEWPORT_JS))}); process.stdout.write(JSON.stringify({body}));"
    out = subprocess.run([NODE, "-e", script], capture_output=True, text=True, timeout=30, check=True)
    return json.loads(out.stdout)


def test_fit_shows_the_bounds_whole_with_a_margin():
    f = run_js("V.fit({x0: -300, x1: 300, y0: -100, y1: 500}, 800, 600)")
    assert (f["cx"], f["cy"]) == (0.0, 200.0)
    assert f["scale"] == pytest.approx(600 / (600 * 1.25))  # the taller side decides
    one = run_js("V.fit(V.bounds([[10, 20]], []), 800, 600)")  # one aircraft: at least 400 m shown
    assert one["scale"] == pytest.approx(600 / (400 * 1.25))
    assert run_js("V.bounds([], [])") is None and run_js("V.bounds([[NaN, 0]], [])") is None
    assert run_js("V.bounds([[0, 0]], [[100, 0, 50]])") == {"x0": 0, "x1": 150, "y0": -50, "y1": 50}


def test_zoom_keeps_the_point_under_the_pointer():
    got = run_js(
        "(() => { const f = {cx: 10, cy: -20, scale: 0.5}, z = V.zoomAt(f, 2, 100, 50, 800, 600);"
        " const P = V.projector(f, 800, 600), Q = V.projector(z, 800, 600);"
        " return [z.scale, P.ex(100), Q.ex(100), P.ny(50), Q.ny(50)]; })()"
    )
    scale, e_before, e_after, n_before, n_after = got
    assert scale == 1.0
    assert e_after == pytest.approx(e_before) and n_after == pytest.approx(n_before)
    assert run_js("V.zoomAt({cx: 0, cy: 0, scale: 40}, 10, 0, 0, 800, 600).scale") == 50  # clamped


def test_pan_moves_the_picture_with_the_pointer():
    # dragging right by 100 px and down by 50 px at 2 px/m: the centre moves 50 m west, 25 m north
    assert run_js("V.pan({cx: 0, cy: 0, scale: 2}, 100, 50)") == {"cx": -50, "cy": 25, "scale": 2}


def test_outside_counts_what_the_map_does_not_show_and_the_scale_bar_is_round():
    assert run_js("V.outside({cx: 0, cy: 0, scale: 1}, 800, 600, [[0, 0], [399, 0], [401, 0], [0, -301]])") == 2
    metres, px = run_js("V.scaleBar({cx: 0, cy: 0, scale: 0.45}, 120)")
    assert metres == 200 and px == pytest.approx(90)
