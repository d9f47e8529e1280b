"""The monitor's web side (aiohttp): the page, its assets from the package, and a websocket that
pushes the feed's latest view to every open page.

Routes: ``/`` the page, its script and style inlined and the current view embedded (all shipped in the package: no CDN, these
machines may have no internet); ``/static/<file>`` the same files one by one; ``/ws`` a websocket: first ``{"type": "hello", "trails",
"view"}``, then ``{"type": "view", ...}`` every ``push_period_s``; ``/api/state`` the same view
as JSON, for scripts and ``curl``. Nothing here writes to the bus.
"""

from __future__ import annotations

import asyncio
import contextlib
import importlib.resources
import json
from collections.abc import Callable

from aiohttp import WSMsgType, web

from mission.monitor.feed import SwarmFeed

_CONTENT_TYPES = {".html": "text/html", ".js": "text/javascript", ".css": "text/css", ".svg": "image/svg+xml"}
_INITIAL_VIEW = b'<script id="initial-view" type="application/json">null</script>'


def _script_safe(text: str) -> bytes:
    """JSON text that cannot end the <script> element it sits in."""
    return text.replace("</", "<\\/").encode()


def _assets() -> dict[str, tuple[bytes, str]]:
    """Every file in the package's ``static/`` folder: name -> (bytes, content type)."""
    folder = importlib.resources.files("mission.monitor").joinpath("static")
    out = {}
    for entry in folder.iterdir():
        suffix = "." + entry.name.rsplit(".", 1)[-1]
        if entry.is_file() and suffix in _CONTENT_TYPES:
            out[entry.name] = (entry.read_bytes(), _CONTENT_TYPES[suffix])
    return out


def _inline_page(assets: dict[str, tuple[bytes, str]]) -> bytes:
    """index.html with its style and script inlined: one request before the websocket opens (on a
    loaded machine every round trip to a starved process costs), and still no external asset."""
    page = assets["index.html"][0].decode()
    css = assets["monitor.css"][0].decode()
    page = page.replace('<link rel="stylesheet" href="/static/monitor.css">', f"<style>\n{css}</style>")
    for name, (body, kind) in sorted(assets.items()):
        if kind == "text/javascript":
            page = page.replace(f'<script src="/static/{name}"></script>', f"<script>\n{body.decode()}</script>")
    return page.encode()


def make_app(feed: SwarmFeed, push_period_s: float = 0.1) -> web.Application:
    """The aiohttp application serving ``feed``."""
    assets = _assets()
    page = _inline_page(assets)
    app = web.Application()

    async def index(request: web.Request) -> web.Response:
        # The current view goes into the page itself, so it draws without waiting for the websocket.
        hello = json.dumps({"type": "hello", "trails": feed.trails(), "view": feed.view()})
        body = page.replace(_INITIAL_VIEW, _INITIAL_VIEW.replace(b">null<", b">" + _script_safe(hello) + b"<"))
        return web.Response(body=body, content_type="text/html", headers={"Cache-Control": "no-store"})

    async def static(request: web.Request) -> web.Response:
        # Only the packaged files by exact name: no path from the request reaches the filesystem.
        asset = assets.get(request.match_info["name"])
        if asset is None:
            raise web.HTTPNotFound()
        return web.Response(body=asset[0], content_type=asset[1], headers={"Cache-Control": "no-store"})

    async def api_state(request: web.Request) -> web.Response:
        return web.json_response(feed.view())

    async def websocket(request: web.Request) -> web.WebSocketResponse:
        ws = web.WebSocketResponse(heartbeat=10.0)
        await ws.prepare(request)

        async def push() -> None:
            with contextlib.suppress(ConnectionError, RuntimeError):
                await ws.send_json({"type": "hello", "trails": feed.trails(), "view": feed.view()})
                while not ws.closed:
                    await asyncio.sleep(push_period_s)
                    await ws.send_json({"type": "view", "view": feed.view()})

        task = asyncio.create_task(push())
        try:
            async for msg in ws:  # the page sends nothing; reading is how its close is noticed
                if msg.type == WSMsgType.ERROR:
                    break
        finally:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task
        return ws

    app.router.add_get("/", index)
    app.router.add_get("/static/{name}", static)
    app.router.add_get("/api/state", api_state)
    app.router.add_get("/ws", websocket)
    return app


async def serve(
    feed: SwarmFeed,
    host: str,
    port: int,
    stop: asyncio.Event,
    on_ready: Callable[[str], None] = lambda url: None,
    push_period_s: float = 0.1,
) -> None:
    """Serve ``feed`` on ``host:port`` (0 = a free port) until ``stop`` is set.

    ``on_ready(url)`` is called once the socket listens. An address in use raises OSError."""
    runner = web.AppRunner(make_app(feed, push_period_s), access_log=None, handle_signals=False)
    await runner.setup()
    try:
        site = web.TCPSite(runner, host, port)
        await site.start()
        bound_host, bound_port = runner.addresses[0][:2]
        shown = f"[{bound_host}]" if ":" in bound_host else bound_host
        on_ready(f"http://{shown}:{bound_port}/")
        await stop.wait()
    finally:
        await runner.cleanup()
