"""The operator's page in headless Chromium (Debian's, driven by Playwright) against a real router,
a real `mission monitor` process and five aircraft flown by a script over the real bus
(``scripted_swarm``): the clock, a colour and a label per aircraft, units in the headers, the view
the operator controls, every alert and the event log, at 1600 and 1024 px wide.

The screenshots go to the test's tmp_path; with ``MONITOR_SCREENSHOTS=DIR`` they are also copied
there (``screens.operator_screenshot``: what they must show).
"""

import re

import pytest

from mission.cli.swarm import builtin_scenario_path
from mission.monitor.colours import aircraft_colour
from mission.monitor.view import facts_from_plan
from mission.plan import build_plan
from mission.scenario import load_scenario
from tests.bus.helpers import free_port, python_cmd, read_line, spawn, stop
from tests.monitor.helpers import start_monitor
from tests.monitor.screens import HEIGHTS, assert_inside, operator_screenshot
from tests.monitor.scripted_swarm import ScriptedSwarm

pytestmark = pytest.mark.integration

IDS = [1, 2, 3, 4, 5]


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """(monitor, scripted swarm) on a fresh router: aircraft 5 flies 805 m off its radius."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = spawn(python_cmd("mission.cli.bus", "--listen", endpoint, "--insecure"))  # a test router
    monitor = None
    try:
        line = read_line(router.stdout, 20.0)
        assert line and "listening on" in line, line
        path = builtin_scenario_path()
        facts = facts_from_plan(build_plan(load_scenario(path)))
        swarm_name = "monitor-operator"
        with ScriptedSwarm(facts, endpoint, swarm_name) as swarm:
            swarm.script.radius_offset_m[5] = 805.0  # the aircraft 5
            monitor = start_monitor("--bus", endpoint, "--swarm", swarm_name, "--scenario", str(path))
            yield monitor, swarm
    finally:
        if monitor is not None:
            stop(monitor.proc)
        stop(router)


def _open(browser, monitor, width, height=800):
    page = browser.new_page(viewport={"width": width, "height": height})
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(monitor.url)
    page.wait_for_function(
        "n => document.querySelectorAll('g.aircraft').length === n &&"
        " document.querySelectorAll('#aircraft-table tbody tr').length === n",
        arg=len(IDS),
        timeout=20_000,
    )
    return page, errors


def _alerts(page, i) -> str:
    return page.locator(f"tr[data-id='{i}'] .col-alerts").inner_text()


def _frame(page) -> dict:
    return page.evaluate("window.monitorFrame()")


def test_clock_colours_labels_and_units(browser, flown):
    monitor, _ = flown
    page, errors = _open(browser, monitor, 1600, 900)
    # Both clocks: the swarm's vehicle time (the script starts at 100 s) and UTC.
    page.wait_for_function("/^T\\+\\d+\\.\\d s$/.test(document.getElementById('clock-vehicle').textContent)")
    vehicle_s = float(page.locator("#clock-vehicle").inner_text()[2:-2])
    assert vehicle_s >= 100.0
    assert re.fullmatch(r"\d\d:\d\d:\d\d", page.locator("#clock-utc").inner_text())
    # Units in the headers themselves, not only in tooltips.
    heads = page.locator("#aircraft-table thead th").all_inner_texts()
    for unit in ("mode", "alt m AMSL", "airspeed m/s", "radius m", "error m", "turn rad/s", "heard s", "alerts"):
        assert any(unit in h.replace("\n", " ") for h in heads), (unit, heads)
    # A colour and a label per aircraft: its marker, its track and its expected orbit, Okabe-Ito by id.
    for i in IDS:
        colour = aircraft_colour(i)
        marker = page.locator(f"g.aircraft[data-id='{i}']")
        assert marker.locator("path").get_attribute("fill") == colour
        assert marker.locator("text").text_content() == str(i)
        assert page.locator(f"tr[data-id='{i}'] .idcell i").evaluate("e => e.style.background") != ""
    page.wait_for_function("document.querySelectorAll('polyline.trail').length === 5", timeout=10_000)
    for i in IDS:
        assert page.locator(f"polyline.trail[data-id='{i}']").get_attribute("stroke") == aircraft_colour(i)
        assert page.locator(f"text.trail-label[data-id='{i}']").text_content() == str(i)
    assert page.locator("circle.orbit[data-leader='1']").get_attribute("stroke") == aircraft_colour(1)
    labels = page.locator("text.expected-label").all_text_contents()
    assert sorted(labels) == ["2: 350 m", "3: 250 m", "4: 220 m", "5: 380 m"], labels
    for i in (2, 3, 4, 5):
        assert page.locator(f"circle.expected-radius[data-id='{i}']").get_attribute("stroke") == aircraft_colour(i)
    assert "1 orbit 300 m" in page.locator("text.orbit-label").text_content()
    # Altitude and airspeed in the table (aircraft 2: 140 m above a 488 m origin, 35 m/s).
    assert page.locator("tr[data-id='2'] .col-alt").inner_text() == "628"
    assert page.locator("tr[data-id='2'] .col-speed").inner_text() == "35.0"
    # The aircraft 5, 805 m off its radius: an alert, and a line in the event log.
    page.wait_for_selector("tr[data-id='5'] .alert-off-radius", timeout=10_000)
    assert "+805 m" in _alerts(page, 5)
    assert "5 off radius +805 m" in page.locator("#event-log").inner_text()
    assert "1 heard (leader, GUIDED)" in page.locator("#event-log").inner_text()
    page.close()
    assert errors == []


def test_the_view_stays_where_the_operator_puts_it(browser, flown):
    monitor, _ = flown
    page, errors = _open(browser, monitor, 1600, 900)
    page.wait_for_function("window.monitorFrame() !== null")
    fitted = _frame(page)
    # No automatic re-scaling: a few seconds of updates leave the window as it was fitted.
    seq = page.evaluate(
        "document.querySelector('#event-log li') ? +document.querySelector('#event-log li').dataset.seq : 0"
    )
    page.wait_for_timeout(1500)  # the page renders at 5 Hz: seven renders
    assert _frame(page) == fitted, seq
    page.click("#zoom-in")
    page.wait_for_timeout(300)
    zoomed = _frame(page)
    assert zoomed["scale"] == pytest.approx(fitted["scale"] * 1.5)
    box = page.locator("#map").bounding_box()
    page.mouse.move(box["x"] + 300, box["y"] + 300)
    page.mouse.down()
    page.mouse.move(box["x"] + 400, box["y"] + 250, steps=5)
    page.mouse.up()
    page.wait_for_timeout(300)
    panned = _frame(page)
    assert panned["cx"] == pytest.approx(zoomed["cx"] - 100 / zoomed["scale"])
    assert panned["cy"] == pytest.approx(zoomed["cy"] - 50 / zoomed["scale"])
    page.mouse.wheel(0, 500)  # zoom out about the pointer
    page.wait_for_timeout(300)
    assert _frame(page)["scale"] < panned["scale"]
    for _ in range(3):
        page.click("#zoom-in")
    page.wait_for_timeout(300)
    held = _frame(page)
    page.wait_for_timeout(1000)
    assert _frame(page) == held  # the page leaves the view where the operator put it ...
    assert "aircraft outside the view: press fit" in page.locator("#outside").inner_text()  # ... and says so
    # "fit" brings back the fitted view; "fence + home" shows the fence circle and home whole.
    page.click("#fit")
    page.wait_for_timeout(300)
    again = _frame(page)  # the swarm as it is now: every aircraft and circle inside the map
    assert again != held and page.locator("#outside").inner_text() == ""
    for b in page.evaluate(
        "[...document.querySelectorAll('g.aircraft path, circle.orbit, circle.expected-radius')]"
        ".map(e => e.getBoundingClientRect().toJSON())"
    ):
        assert box["x"] - 1 <= b["left"] and b["right"] <= box["x"] + box["width"] + 1, b
        assert box["y"] - 1 <= b["top"] and b["bottom"] <= box["y"] + box["height"] + 1, b
    assert page.locator("circle.fence").count() == 1
    page.click("#fit-fence")
    page.wait_for_timeout(300)
    # (read in one go: the circles are redrawn at every render)
    fence, home = page.evaluate(
        "['circle.fence', 'rect.home'].map(s => document.querySelector(s).getBoundingClientRect().toJSON())"
    )
    for b in (fence, home):
        assert box["x"] <= b["left"] and b["right"] <= box["x"] + box["width"] + 1, b
        assert box["y"] <= b["top"] and b["bottom"] <= box["y"] + box["height"] + 1, b
    assert fence["width"] > 0.6 * min(box["width"], box["height"])
    page.close()
    assert errors == []


def test_every_alert_and_its_event(browser, flown):
    monitor, swarm = flown
    page, errors = _open(browser, monitor, 1600, 900)
    log = page.locator("#event-log")
    try:
        swarm.script.override.add(4)  # a pilot takes 4 out of GUIDED
        page.wait_for_selector("tr[data-id='4'] .alert-pilot-override", timeout=10_000)
        assert page.locator("tr[data-id='4'] .col-mode").inner_text() == "not GUIDED"
        swarm.script.override.discard(4)
        page.wait_for_selector("tr[data-id='4'] .alert-pilot-override", state="detached", timeout=10_000)
        page.wait_for_function("document.getElementById('event-log').innerText.includes('4 mode not GUIDED -> GUIDED')")
        assert "4 mode GUIDED -> not GUIDED" in log.inner_text()

        swarm.script.climb_m[3] = 330.0  # 430 m above the origin, over the 400 m ceiling
        page.wait_for_selector("tr[data-id='3'] .alert-fence", timeout=10_000)
        assert "fence: 430 m up > 400 m" in _alerts(page, 3)
        # ... and its agent passes on what the vehicle says (the bus's event key)
        swarm.say(3, "vehicle", "Fence breached")
        page.wait_for_selector("#event-log li[data-id='3'][data-level='warn']:has-text('3 says: Fence breached')")

        swarm.script.beside[2] = 1  # 2 flies 25 m beside 1, 5 m above (the scenario asks 20 m)
        page.wait_for_selector("tr[data-id='1'] .alert-separation", timeout=10_000)
        page.wait_for_selector("tr[data-id='2'] .alert-separation", timeout=10_000)
        assert "25 m from 1" in _alerts(page, 2)
        swarm.script.beside.clear()
        page.wait_for_selector("tr[data-id='2'] .alert-separation", state="detached", timeout=10_000)
        assert "2 separation cleared" in log.inner_text()

        swarm.leave(4)  # 4's agent gone: 4 stale, and 5 (steering from 4) has lost its neighbour
        page.wait_for_selector("tr[data-id='4'].stale .alert-stale", timeout=15_000)
        page.wait_for_selector("tr[data-id='5'] .alert-lost-neighbour", timeout=10_000)
        assert "out-neighbour 4 stale" in _alerts(page, 5)
        assert "4 stale" in log.inner_text() and "5 out-neighbour 4 stale" in log.inner_text()
        assert page.locator("g.aircraft[data-id='4']").get_attribute("class") == "aircraft stale"
        # Failsafe: schema 1 carries no mode; its alert is tested on the pure logic (test_alerts).
    finally:
        page.close()
    assert errors == []


@pytest.mark.parametrize("width", [1024, 1279, 1280, 1400, 1920])
def test_no_column_is_cut_off_at_any_width(browser, flown, width):
    monitor, swarm = flown
    swarm.script.radius_offset_m.update({2: -103.0, 3: -93.0})  # long alerts in several rows
    page, errors = _open(browser, monitor, width, 800)
    try:
        page.wait_for_selector("tr[data-id='3'] .alert-off-radius", timeout=10_000)
        assert page.evaluate("document.documentElement.scrollWidth") <= width
        pane = page.evaluate("(e => [e.scrollWidth, e.clientWidth])(document.getElementById('table-pane'))")
        assert pane[0] <= pane[1], pane  # the table fits its pane: no column scrolled out of sight
        for selector in ("#aircraft-table th.alerts-head", "#aircraft-table td.col-alerts", "#fit", "#clock-utc"):
            assert_inside(page, selector, width, 10_000)
    finally:
        swarm.script.radius_offset_m.pop(2)
        swarm.script.radius_offset_m.pop(3)
        page.close()
    assert errors == []


@pytest.mark.parametrize("width", [1600, 1024])
def test_screenshots_show_what_an_operator_needs(browser, flown, width, tmp_path):
    monitor, _ = flown
    page, errors = _open(browser, monitor, width, HEIGHTS[width])
    page.wait_for_function("document.querySelectorAll('polyline.trail').length >= 4", timeout=10_000)
    operator_screenshot(page, width, tmp_path / f"monitor-{width}.png", IDS)
    page.close()
    assert errors == []
