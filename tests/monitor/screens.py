"""What an operator's screenshot of the monitor must show, checked on the page and on the picture."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from PIL import Image

from mission.monitor.colours import aircraft_colour

# What must be inside the viewport at every width: the clocks, the view's buttons, every
# aircraft's label, the table (its alerts column included) and the newest line of the event log.
MUST_BE_VISIBLE = (
    "#clock-vehicle", "#clock-utc", "#fit", "#fit-fence", "text.aircraft-label",
    "#aircraft-table th.alerts-head", "#aircraft-table td.col-alerts", "#aircraft-table td.col-mode",
    "#aircraft-table td.col-speed", "#log-pane", "#event-log li:first-child",
)  # fmt: skip
HEIGHTS = {1600: 900, 1024: 768}


def assert_inside(page, selector: str, width: int, height: int) -> None:
    """Every element matching ``selector`` is drawn and wholly inside the ``width x height`` viewport."""
    boxes = page.locator(selector).evaluate_all("els => els.map(e => e.getBoundingClientRect().toJSON())")
    assert boxes, f"nothing matches {selector}"
    for b in boxes:
        assert b["width"] > 0 and b["height"] > 0, (selector, b)
        assert 0 <= b["left"] and b["right"] <= width + 0.5, (selector, b, width)
        assert 0 <= b["top"] and b["bottom"] <= height + 0.5, (selector, b, height)


def pixels_of(path: Path, hex_colour: str, tolerance: int = 6) -> int:
    """How many pixels of the picture at ``path`` are within ``tolerance`` of ``hex_colour``."""
    want = tuple(int(hex_colour[k : k + 2], 16) for k in (1, 3, 5))
    with Image.open(path) as image:
        colours = image.convert("RGB").getcolors(maxcolors=1 << 22)
    return sum(n for n, rgb in colours if all(abs(c - w) <= tolerance for c, w in zip(rgb, want)))


def operator_screenshot(page, width: int, path: Path, ids) -> Path:
    """Resize to ``width``, fit the view, take the picture and check what it must show.

    The picture is written before the checks (a failing layout leaves it to look at) and also
    copied into ``$MONITOR_SCREENSHOTS`` when that is set (``docs/img`` keeps a real run's)."""
    height = HEIGHTS[width]
    page.set_viewport_size({"width": width, "height": height})
    page.mouse.move(2, height - 2)
    drawn = page.evaluate("window.monitorRenders")
    page.click("#fit")  # the swarm as it is now (the page fitted it once, when it opened)
    page.mouse.move(2, height - 2)
    page.wait_for_function("n => window.monitorRenders >= n + 2", arg=drawn)  # drawn in the new frame
    page.screenshot(path=str(path))
    if os.environ.get("MONITOR_SCREENSHOTS"):
        shutil.copy(path, Path(os.environ["MONITOR_SCREENSHOTS"]) / path.name)
    assert page.evaluate("document.documentElement.scrollWidth") <= width  # nothing cut off on the right
    for selector in MUST_BE_VISIBLE:
        assert_inside(page, selector, width, height)
    labels = page.locator("text.aircraft-label").all_text_contents()
    assert sorted(int(t.split()[0]) for t in labels) == sorted(ids), labels
    with Image.open(path) as image:
        assert image.size == (width, height)
    # The test looks at the picture: every live aircraft's colour is on it (marker, track, orbit).
    for i in ids:
        if "stale" not in page.locator(f"g.aircraft[data-id='{i}']").get_attribute("class"):
            assert pixels_of(path, aircraft_colour(i)) > 60, (i, aircraft_colour(i))
    return path
