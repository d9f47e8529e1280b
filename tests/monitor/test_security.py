"""No web page can read the monitor (docs/guides/monitor-and-reports.md): Host and Origin checks on
every route, the optional token, the client cap, no HTML parsed from data in the page's scripts,
and the agents' plausibility checks on the feed.

The server tests drive the real aiohttp application over loopback HTTP (aiohttp's test server)."""

from __future__ import annotations

import asyncio
import re
import time

import aiohttp
import pytest
from aiohttp.test_utils import TestClient, TestServer

from mission.bus import BusConfig, Plausibility, StateMessage, SwarmBus
from mission.monitor.feed import SwarmFeed
from mission.monitor.guard import TOKEN_COOKIE, Guard
from mission.monitor.server import make_app
from mission.scenario import scenario_from_toml
from tests.conftest import ROOT
from tests.waiting import wait_for

ROUTES = ("/", "/api/state", "/static/monitor.js", "/ws")
STATIC = ROOT / "mission" / "monitor" / "static"


def _run(check, guard: Guard | None = None):
    """``await check(client)`` against the real app on a loopback port."""

    async def main():
        feed = SwarmFeed(BusConfig(swarm="sectest"))  # never started: its "connecting" view is served
        app = make_app(feed, 0.05) if guard is None else make_app(feed, 0.05, guard)  # the default: as shipped
        async with TestClient(TestServer(app)) as client:
            await check(client)

    asyncio.run(main())


def _host(client: TestClient) -> str:
    return f"127.0.0.1:{client.port}"


async def _get(client: TestClient, path: str, **headers) -> int:
    if path == "/ws":  # a websocket upgrade: its refusal is the handshake's status
        try:
            ws = await client.ws_connect(path, headers=headers)
        except aiohttp.WSServerHandshakeError as exc:
            return exc.status
        await ws.close()
        return 101
    async with client.get(path, headers=headers) as r:
        return r.status


@pytest.mark.integration
def test_dns_rebinding_host_is_refused_on_every_route():
    async def check(client):
        for path in ROUTES:
            assert await _get(client, path, Host=f"evil.example:{client.port}") == 421, path
            assert await _get(client, path, Host=f"127.0.0.1.evil.example:{client.port}") == 421, path
            assert await _get(client, path, Host=_host(client)) in (200, 101), path
            assert await _get(client, path, Host=f"localhost:{client.port}") in (200, 101), path

    _run(check)


@pytest.mark.integration
def test_an_allowed_name_is_served():
    async def check(client):
        assert await _get(client, "/api/state", Host="monitor.field.lan") == 200
        assert await _get(client, "/api/state", Host="other.field.lan") == 421

    _run(check, Guard(allowed_hosts=["monitor.field.lan"]))


@pytest.mark.integration
def test_cross_origin_requests_are_refused_on_every_route():
    async def check(client):
        for path in ROUTES:
            assert await _get(client, path, Origin="http://evil.example") == 403, path
            assert await _get(client, path, Origin=f"http://localhost:{client.port}") == 403, path  # not its Host
            assert await _get(client, path, Origin="null") == 403, path
            assert await _get(client, path, Origin=f"http://{_host(client)}") in (200, 101), path
            assert await _get(client, path) in (200, 101), path  # scripts and curl send no Origin

    _run(check)


@pytest.mark.integration
def test_the_token_is_required_when_set():
    async def check(client):
        for path in ROUTES:
            assert await _get(client, path) == 401, path
            assert await _get(client, path, Authorization="Bearer wrong") == 401, path
            assert await _get(client, path, Authorization="Bearer s3cret-token") in (200, 101), path
        async with client.get("/api/state", params={"token": "nope"}) as r:
            assert r.status == 401
        # The page opened with ?token= gets a same-site cookie its websocket and assets then carry.
        async with client.get("/", params={"token": "s3cret-token"}) as r:
            assert r.status == 200 and TOKEN_COOKIE in r.cookies
            assert r.cookies[TOKEN_COOKIE]["samesite"] == "Strict" and r.cookies[TOKEN_COOKIE]["httponly"]
        assert await _get(client, "/ws") == 101
        assert await _get(client, "/static/monitor.js") == 200

    _run(check, Guard(token="s3cret-token"))


@pytest.mark.integration
def test_websocket_clients_are_capped():
    async def check(client):
        first = [await client.ws_connect("/ws") for _ in range(3)]
        for ws in first:
            assert (await ws.receive_json())["type"] == "hello"
        assert await _get(client, "/ws") == 503
        async with client.get("/api/state") as r:
            assert r.status == 200  # the cap is on pages held open, not on one-off reads
        await first[0].close()
        deadline = time.monotonic() + 10
        while await _get(client, "/ws") != 101:  # the server notices the close, then admits again
            assert time.monotonic() < deadline, "a freed slot was never given back"
            await asyncio.sleep(0.05)
        for ws in first[1:]:
            await ws.close()

    _run(check, Guard(max_clients=3))


def test_guard_rules_without_a_server():
    g = Guard(allowed_hosts=["Monitor.Lan"], token="t")
    assert g.host_allowed("127.0.0.1:8080") and g.host_allowed("[::1]:80") and g.host_allowed("10.0.0.5")
    assert g.host_allowed("monitor.lan:8080") and g.host_allowed("localhost") and g.host_allowed("app.localhost")
    assert not g.host_allowed("evil.example") and not g.host_allowed(None) and not g.host_allowed("a:b:c")
    assert not g.host_allowed("localhost.evil.example")
    assert g.origin_allowed(None, "x:1") and g.origin_allowed("http://x:1", "x:1")
    assert not g.origin_allowed("http://x:2", "x:1") and not g.origin_allowed("file://", "x:1")


def test_the_page_scripts_never_parse_html_from_data():
    offenders = []
    for path in sorted(STATIC.glob("*.js")) + [STATIC / "index.html"]:
        for k, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if re.search(r"innerHTML|outerHTML|insertAdjacentHTML|document\.write|\beval\(|new Function", line):
                offenders.append(f"{path.name}:{k}: {line.strip()}")
    assert not offenders, "\n".join(offenders)


SCENARIO = """
schema = 1
[world]
target = [0.0, 0.0]
origin = { lat = 47.0, lon = 8.0 }
[defaults]
bank_limits_deg = [30.0, 30.0]
[[vehicle]]
id = 1
role = "leader"
position = [300.0, 0.0]
course_deg = 0.0
speed = 25.0
orbit_radius = 300.0
[[vehicle]]
id = 2
role = "follower"
position = [-300.0, 0.0]
course_deg = 0.0
speed = 25.0
"""


def _state(aircraft_id: int, t: float, speed: float) -> StateMessage:
    return StateMessage(
        id=aircraft_id, role="leader" if aircraft_id == 1 else "follower", time_s=t, x_m=300.0, y_m=0.0,
        lat_deg=47.0, lon_deg=8.0, alt_m=100.0, gamma_rad=0.0, speed_mps=speed, turn_rate_radps=0.0,
        out_neighbour=None if aircraft_id == 1 else 1, hops=0 if aircraft_id == 1 else 1, root_leader=1,
        pilot_override=False,
    )  # fmt: skip


@pytest.mark.integration
def test_the_feed_drops_states_the_agents_would_drop(router):
    scenario = scenario_from_toml(SCENARIO, source="sec.toml")
    config = BusConfig(swarm=f"monsec{time.time_ns() % 10**9}", connect=(router.endpoint,))
    plausible = Plausibility.from_scenario(scenario)
    with (
        SwarmFeed(config, plausibility=plausible) as checked,
        SwarmFeed(config) as unchecked,
        SwarmBus(config, own_id=1, listen_all=False) as one,
        SwarmBus(config, own_id=2, listen_all=False) as two,
    ):
        ids = lambda feed: {a["id"] for a in feed.view()["aircraft"]}  # noqa: E731
        t0 = time.monotonic()

        def publish_and_see() -> bool:
            t = time.monotonic() - t0
            one.publish_state(_state(1, t, 25.0))
            two.publish_state(_state(2, t, 5000.0))  # 200 times its scenario speed
            return 1 in ids(checked) and 2 in ids(unchecked)

        wait_for(publish_and_see, timeout_s=20, what="both feeds hear the swarm")
        assert 2 not in ids(checked), checked.view()["aircraft"]
        assert checked.view()["bus"]["dropped"] > 0
