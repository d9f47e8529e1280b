"""`mission monitor` as a process against a real router: page and assets served from the package,
the view over HTTP and the websocket, and a bus that comes and goes (router started late,
killed, restarted on the same endpoint)."""

import asyncio
import json
import signal
import subprocess
import sys

import aiohttp
import pytest

from mission.bus import BusConfig, SwarmBus
from tests.bus.helpers import REPO, follower, free_port, leader, python_cmd, read_line, spawn, stop
from tests.monitor.helpers import start_monitor
from tests.waiting import wait_for

pytestmark = pytest.mark.integration


def _router_on(endpoint: str) -> subprocess.Popen:
    proc = spawn(python_cmd("mission.cli.bus", "--listen", endpoint))
    line = read_line(proc.stdout, 20.0)
    assert line and "listening on" in line, line
    return proc


def _rows(monitor) -> dict[int, dict]:
    return {r["id"]: r for r in monitor.state()["aircraft"]}


def test_page_assets_and_a_bus_that_comes_and_goes():
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    swarm = "hmonitor-comes-goes"
    monitor = start_monitor("--bus", endpoint, "--swarm", swarm, "--stale-after", "1.0")
    router = publisher = None
    try:
        # No router yet: the page is served and says it is waiting.
        status, ctype, body = monitor.get("/")
        assert (status, ctype) == (200, "text/html") and b"circumnav monitor" in body
        assert b"function connect()" in body and b"#map-pane" in body  # script and style inlined
        assert b'src="/static/' not in body and b'href="/static/' not in body
        for name, kind in [("monitor.js", "text/javascript"), ("monitor.css", "text/css")]:
            status, ctype, body = monitor.get(f"static/{name}")
            assert (status, ctype) == (200, kind) and len(body) > 500
        assert monitor.get("static/..%2Fview.py")[0] == 404
        assert monitor.get("static/nothing.js")[0] == 404
        assert monitor.state()["bus"]["state"] == "connecting"

        # The router appears; two aircraft publish.
        router = _router_on(endpoint)
        publisher = [
            SwarmBus(BusConfig(swarm=swarm, connect=(endpoint,)), own_id=i, listen_all=False).open() for i in (1, 2)
        ]

        def publish(k: int) -> None:
            publisher[0].publish_state(leader(1, time_s=float(k), x_m=float(k)))
            publisher[1].publish_state(follower(2, time_s=float(k), x_m=-float(k)))

        k = 0

        def fresh() -> bool:
            nonlocal k
            k += 1
            publish(k)
            rows = _rows(monitor)
            return set(rows) == {1, 2} and not any(r["stale"] for r in rows.values())

        wait_for(fresh, 30.0, lambda: f"both rows fresh: {monitor.state()}", period_s=0.05)
        state = monitor.state()
        assert state["bus"]["state"] == "connected" and state["bus"]["alive"] == 2
        # the clocks and the event log (bus-derived) come with the view
        assert state["utc"].endswith("Z") and state["vehicle_time_s"] >= 1.0
        texts = [e["text"] for e in state["events"]]
        assert "bus connected" in texts and "1 heard (leader, GUIDED)" in texts, texts
        assert [e["seq"] for e in state["events"]] == sorted(e["seq"] for e in state["events"])
        assert [(r["id"], r["role"], r["out_neighbour"]) for r in state["aircraft"]] == [
            (1, "leader", None),
            (2, "follower", 1),
        ]

        # The router dies: every row turns stale, none disappears.
        stop(router, signal.SIGKILL)
        router = None
        wait_for(lambda: all(r["stale"] for r in _rows(monitor).values()), 15.0, "every row stale", period_s=0.05)
        texts = [e["text"] for e in monitor.state()["events"]]
        assert "1 stale" in texts and "2 stale" in texts, texts
        assert set(_rows(monitor)) == {1, 2}

        # Back on the same endpoint: zenoh clients reconnect; rows are fresh again.
        router = _router_on(endpoint)
        wait_for(fresh, 30.0, lambda: f"both rows fresh: {monitor.state()}", period_s=0.05)
        assert monitor.proc.poll() is None
    finally:
        for bus in publisher or []:
            bus.close()
        if router is not None:
            assert stop(router) == 0
        assert stop(monitor.proc) == 0, "mission monitor did not stop cleanly on SIGTERM"


def test_websocket_hello_then_views(router):
    swarm = "hmonitor-ws"
    monitor = start_monitor("--bus", router.endpoint, "--swarm", swarm)
    try:
        with SwarmBus(BusConfig(swarm=swarm, connect=(router.endpoint,)), own_id=7, listen_all=False) as bus:
            for k in range(1, 4):  # three points of a trail, 0.5 vehicle s apart
                bus.publish_state(leader(7, time_s=0.5 * k, x_m=10.0 * k))
                wait_for(
                    lambda: _rows(monitor).get(7, {}).get("x") == 10.0 * k, 20.0, f"trail point {k}", period_s=0.02
                )

            async def listen() -> list[dict]:
                async with aiohttp.ClientSession() as http, http.ws_connect(monitor.url + "ws") as ws:
                    return [json.loads((await ws.receive(timeout=10)).data) for _ in range(3)]

            hello, first, second = asyncio.run(listen())
            # The page itself carries the same hello, so it draws before its websocket is open.
            page = monitor.get("/")[2].decode()
            embedded = page.split('<script id="initial-view" type="application/json">', 1)[1].split("</script>", 1)[0]
            embedded = json.loads(embedded)
        assert hello["type"] == "hello" and hello["trails"] == {
            "7": [[10.0, -3.25, 0.5], [20.0, -3.25, 1.0], [30.0, -3.25, 1.5]]
        }
        assert [r["id"] for r in hello["view"]["aircraft"]] == [7]
        assert embedded["type"] == "hello" and embedded["trails"] == hello["trails"]
        assert [r["id"] for r in embedded["view"]["aircraft"]] == [7]
        assert first["type"] == second["type"] == "view"
        assert first["view"]["aircraft"][0]["x"] == 30.0
    finally:
        assert stop(monitor.proc) == 0


@pytest.mark.parametrize(
    "args, message",
    [
        (["--port", "70000"], "--port must be in 0..65535"),
        (["--stale-after", "0"], "--stale-after must be > 0"),
        (["--zenoh-config", "/nonexistent/monitor.json5"], "no such file"),
        (["--scenario", "/nonexistent/s.toml"], "s.toml"),
        (["--swarm", "a/b"], "swarm name"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, message):
    r = subprocess.run(
        [sys.executable, "-m", "mission.cli.monitor", *args], cwd=REPO, capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 2, r
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mission monitor: error:") and message in lines[0], r.stderr


def test_a_port_in_use_is_one_line():
    import socket

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        r = subprocess.run(
            [sys.executable, "-m", "mission.cli.monitor", "--port", str(port), "--bus", "tcp/127.0.0.1:1"],
            cwd=REPO,
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "address" in r.stderr.lower() or "in use" in r.stderr.lower(), r.stderr


def test_on_a_secured_bus_with_the_monitor_credential(tmp_path):
    import types

    from mission.bus.secure import make_deployment
    from tests.bus.helpers import start_router

    swarm = "hmonitor-secure"
    keys = make_deployment(types.SimpleNamespace(ids=(1, 2)), tmp_path / "keys", swarm=swarm)
    router = start_router(scheme="tls", zenoh_config=keys.router_config(1))
    monitor = start_monitor("--bus", router.endpoint, "--swarm", swarm, "--zenoh-config", str(keys.monitor_config()))
    aircraft = None
    try:
        aircraft = SwarmBus(
            BusConfig(swarm=swarm, connect=(router.endpoint,), zenoh_config=keys.agent_config(2)),
            own_id=2,
            listen_all=False,
        ).open()
        k = 0

        def heard() -> bool:
            nonlocal k
            k += 1
            aircraft.publish_state(follower(2, time_s=float(k)))
            rows = _rows(monitor)
            return 2 in rows and not rows[2]["stale"]

        wait_for(heard, 30.0, lambda: f"aircraft 2 heard, fresh: {monitor.state()}", period_s=0.05)
        assert monitor.state()["bus"]["state"] == "connected"
    finally:
        if aircraft is not None:
            aircraft.close()
        assert stop(monitor.proc) == 0
        stop(router.proc)


def test_swarm_refuses_a_bad_monitor_port_before_starting_anything():
    r = subprocess.run(
        [sys.executable, "-m", "mission.cli", "swarm", "--monitor", "70000"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and r.stderr.strip().splitlines()[-1] == (
        "mission swarm: error: --monitor must be a port in 0..65535, got 70000"
    ), r.stderr
