"""The monitor page in a real browser (Debian's headless Chromium driven by Playwright) against a
running mock swarm: real router, vehicles, agents and `mission monitor` processes on 127.0.0.1,
the monitor started by the swarm itself (``SwarmOptions.monitor_port``, i.e. `--monitor PORT`).

Screenshots are written into the test's tmp_path (``monitor.png`` live, ``monitor-1600.png`` and
``monitor-1024.png`` checked by ``screens.operator_screenshot``, ``monitor-stale.png``
after an agent is killed) for a person to look at.
"""

import json
import os
import signal
import urllib.request

import pytest

from mission.cli.swarm import builtin_scenario_path
from mission.plan import build_plan
from mission.scenario import load_scenario
from mission.swarm.run import Swarm, SwarmOptions
from tests.link.raw_station import RawStation
from tests.monitor.screens import operator_screenshot
from vehicles.mavlink_io import signing_key
from vehicles.mavlink_profile import mavlink as M

pytestmark = [pytest.mark.integration, pytest.mark.slow]

CUSTOM_MODE = 1.0  # MAV_MODE_FLAG_CUSTOM_MODE_ENABLED: param 2 is an ArduPlane mode number
LOITER, GUIDED = 12.0, 15.0
K = 2.0  # slow enough to leave the 2-core machine to the browser, fast enough to move visibly
FIRST_PAINT_S = 3.0  # issue 12: within 3 s of opening, a marker and a row per aircraft (measured, said)


def _markers(page) -> dict[int, dict]:
    return {
        int(m["id"]): m
        for m in page.eval_on_selector_all(
            "g.aircraft",
            "els => els.map(e => ({id: e.dataset.id, role: e.dataset.role, x: +e.dataset.x, y: +e.dataset.y,"
            " stale: e.classList.contains('stale')}))",
        )
    }


def _rows(page) -> dict[int, dict]:
    return {
        int(r["id"]): r
        for r in page.eval_on_selector_all(
            "#aircraft-table tbody tr",
            "els => els.map(e => ({id: e.dataset.id, role: e.dataset.role, stale: e.classList.contains('stale'),"
            " alerts: e.querySelector('.col-alerts').innerText}))",
        )
    }


def _swarm_key(swarm) -> bytes | None:
    path = getattr(swarm, "signing_key_file", None)
    return None if path is None else signing_key(path.read_text())


def _api_state(swarm) -> dict:
    with urllib.request.urlopen(swarm.monitor_url + "api/state", timeout=10) as r:
        return json.load(r)


def test_the_page_shows_the_swarm_live_and_marks_a_killed_agent_stale(browser, tmp_path):
    path = builtin_scenario_path()
    plan = build_plan(load_scenario(path))
    roles = {v.id: v.role for v in plan.vehicles}
    # secure=True as `mission swarm` by default: the monitor joins with the run's monitor credential
    opts = SwarmOptions(
        scenario_path=path, time_scale=K, duration_s=600.0, log_dir=tmp_path, monitor_port=0, secure=True
    )
    with Swarm(plan, opts) as swarm:
        assert swarm.monitor_url.startswith("http://127.0.0.1:")
        # A browser that has shown the page once (a person's browser is already running): what is
        # measured is the monitor's page, not Chromium's cold start of a renderer on a busy machine.
        warm = browser.new_page()
        warm.goto(swarm.monitor_url)
        page = browser.new_page(viewport={"width": 1400, "height": 800})
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))

        # Arrange / Act: open the page while the swarm flies.
        page.goto(swarm.monitor_url)
        try:
            page.wait_for_function(
                "n => document.querySelectorAll('g.aircraft').length === n &&"
                " document.querySelectorAll('#aircraft-table tbody tr').length === n",
                arg=len(roles),
                polling=50,
                timeout=15_000,  # the behaviour: every aircraft shown; the 3 s target is measured below
            )
        except Exception as exc:  # say what the page and the monitor had instead
            raise AssertionError(f"page: {_markers(page)} {_rows(page)}; monitor: {_api_state(swarm)}") from exc
        # The page's own clock (ms since navigation started) when it first drew them all: what the
        # person opening it waits, without the test driver's polling and round trips.
        shown_ms = page.evaluate("n => window.monitorFirstShown[n]", len(roles))

        # Assert: one marker and one row per aircraft, right ids and roles, none stale.
        markers, rows = _markers(page), _rows(page)
        assert {i: m["role"] for i, m in markers.items()} == roles
        assert {i: r["role"] for i, r in rows.items()} == roles
        assert not any(m["stale"] for m in markers.values()) and not any(r["stale"] for r in rows.values())
        timings = page.evaluate(
            "() => [...performance.getEntriesByType('navigation').flatMap(n => [['request', n.requestStart],"
            " ['response', n.responseEnd], ['page loaded', n.loadEventEnd]]),"
            " ...performance.getEntriesByType('resource').map(r => [r.name.split('/').pop(), r.responseEnd]),"
            " ...performance.getEntriesByType('mark').map(m => [m.name, m.startTime]),"
            " ...Object.entries(window.monitorFirstShown).map(([k, t]) => [`${k} shown`, t])].map(([k, t]) => [k, Math.round(t)])"
        )
        # Performance is measured, not asserted: a loaded machine must not fail the behaviour. The
        # figure (and the 3 s target) is said, and kept beside the screenshots.
        assert shown_ms is not None and shown_ms > 0, timings
        verdict = "within" if shown_ms <= FIRST_PAINT_S * 1000 else "OVER"
        print(f"monitor first view: all aircraft shown {shown_ms:.0f} ms after opening ({verdict} {FIRST_PAINT_S:g} s)")
        (tmp_path / "first_view_ms.txt").write_text(f"{shown_ms:.0f} {timings}\n")

        # Positions change between two snapshots (every aircraft flies at constant airspeed).
        before = _markers(page)
        page.wait_for_function(
            "before => [...document.querySelectorAll('g.aircraft')].every(e =>"
            " Math.hypot(+e.dataset.x - before[e.dataset.id][0], +e.dataset.y - before[e.dataset.id][1]) > 5)",
            arg={str(i): [m["x"], m["y"]] for i, m in before.items()},
            timeout=20_000,
        )
        after = _markers(page)
        assert all(abs(after[i]["x"] - before[i]["x"]) + abs(after[i]["y"] - before[i]["y"]) > 5 for i in roles)

        # The page draws the target, the leader's orbit, followers' expected radii and the edges.
        assert page.locator("#target circle").count() == 1
        assert page.locator("circle.orbit[data-leader='1']").count() == 1
        assert page.locator("circle.expected-radius").count() == 4
        assert page.locator("circle.fence").count() == 1  # the built-in scenario's [safety] circle
        page.wait_for_function("document.querySelectorAll('line.edge').length === 4", timeout=10_000)
        assert page.locator("polyline.trail").count() == len(roles)

        # Hover shows lat/lon (from the aircraft's own message).
        box = page.locator("g.aircraft[data-id='3'] path").bounding_box()
        page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
        page.wait_for_selector("#tooltip:not([hidden])", timeout=5_000)
        tip = page.locator("#tooltip").inner_text()
        assert "aircraft 3" in tip and "lat 47.3" in tip and "lon 8.5" in tip
        page.mouse.move(5, 5)  # away again, so the screenshot shows the map
        page.screenshot(path=str(tmp_path / "monitor.png"))
        # The operator's two widths on the real swarm (docs/img keeps these, MONITOR_SCREENSHOTS=docs/img).
        for width in (1600, 1024):
            operator_screenshot(page, width, tmp_path / f"monitor-{width}.png", list(roles))
        page.set_viewport_size({"width": 1400, "height": 800})

        # A ground station takes aircraft 2 out of GUIDED (signed, like the swarm's own link): its
        # agent stops steering and says so on the bus; the page shows it. Back in GUIDED, it clears.
        station = RawStation(int(swarm.vehicle_urls[2].rsplit(":", 1)[1]), key=_swarm_key(swarm))
        try:
            station.hello()
            assert station.command(M.MAV_CMD_DO_SET_MODE, CUSTOM_MODE, LOITER, target=2) == M.MAV_RESULT_ACCEPTED
            page.wait_for_selector("tr[data-id='2'] .alert-pilot-override", timeout=15_000)
            assert (
                page.locator("tr[data-id='2'] .col-mode").inner_text() == "LOITER"
            )  # the mode by name (the state says it)
            # the agent's own word for it, on the bus's event key, in the page's event log
            page.wait_for_selector("#event-log li[data-id='2']:has-text('2 pilot override: vehicle switched to')")
            assert station.command(M.MAV_CMD_DO_SET_MODE, CUSTOM_MODE, GUIDED, target=2) == M.MAV_RESULT_ACCEPTED
            page.wait_for_selector("tr[data-id='2'] .alert-pilot-override", state="detached", timeout=15_000)
            assert page.locator("tr[data-id='2'] .col-mode").inner_text() == "GUIDED"
        finally:
            station.close()

        # Killing an agent turns its row (and marker) stale; the others stay live.
        os.kill(swarm.agents[4].pid, signal.SIGKILL)
        page.wait_for_selector("#aircraft-table tbody tr[data-id='4'].stale", timeout=15_000)
        rows, markers = _rows(page), _markers(page)
        assert "stale" in rows[4]["alerts"] and markers[4]["stale"]
        assert not any(rows[i]["stale"] for i in roles if i != 4)
        page.screenshot(path=str(tmp_path / "monitor-stale.png"))
        page.close()
        warm.close()
        assert errors == []
    assert (tmp_path / "monitor.png").stat().st_size > 10_000
