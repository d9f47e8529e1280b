"""The operator's page shows the scenario's wind: an arrow pointing where it blows and a label
saying where it comes from (headless Chromium against a real router and `mission monitor`
process, aircraft of config/wind.toml flown by a script over the real bus)."""

import math

import pytest

from mission.monitor.view import facts_from_plan
from mission.plan import build_plan
from mission.scenario import load_scenario
from tests.bus.helpers import free_port, python_cmd, read_line, spawn, stop
from tests.conftest import CONFIG
from tests.monitor.helpers import start_monitor
from tests.monitor.scripted_swarm import ScriptedSwarm

pytestmark = pytest.mark.integration


def test_the_wind_arrow_points_where_the_wind_blows(browser):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = spawn(python_cmd("mission.cli.bus", "--listen", endpoint, "--insecure"))  # a test router
    monitor = None
    try:
        line = read_line(router.stdout, 20.0)
        assert line and "listening on" in line, line
        path = CONFIG / "wind.toml"
        facts = facts_from_plan(build_plan(load_scenario(path)))
        with ScriptedSwarm(facts, endpoint, "monitor-wind"):
            monitor = start_monitor("--bus", endpoint, "--swarm", "monitor-wind", "--scenario", str(path))
            page = browser.new_page(viewport={"width": 1600, "height": 900})
            errors = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(monitor.url)
            page.wait_for_selector("#wind line.wind-arrow", timeout=20_000)
            arrow = page.locator("#wind line.wind-arrow")
            x1, y1, x2, y2 = (float(arrow.get_attribute(a)) for a in ("x1", "y1", "x2", "y2"))
            # From 250 deg it blows towards 070; on the page north is up (y grows downwards).
            assert math.degrees(math.atan2(x2 - x1, y1 - y2)) % 360 == pytest.approx(70.0, abs=0.5)
            assert page.locator("#wind text.wind-label").text_content() == "wind 6.5 m/s from 250°, light turbulence"
            assert not errors, errors
            page.close()
    finally:
        if monitor is not None:
            stop(monitor.proc)
        stop(router)
