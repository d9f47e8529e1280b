"""Who may read the monitor: the checks every route passes first (docs/guides/monitor-and-reports.md).

- **Host**: a DNS-rebinding page reaches this server under *its own* name (``Host: evil.example``),
  so a request is served only when its Host is an IP literal, ``localhost``, this machine's name
  or a name given with ``--allow-host``. A name the attacker controls never is.
- **Origin**: a page of another site may open a websocket to any address the browser can reach
  (the same-origin policy does not cover websockets) and sends its own Origin; a request with an
  Origin is served only if that Origin is this server as the Host names it. Scripts and ``curl``
  send no Origin and pass.
- **Token** (optional, ``--token`` or ``CIRCUMNAV_MONITOR_TOKEN``): asked as ``?token=``, an
  ``Authorization: Bearer`` header or the cookie the page gets when opened with ``?token=``;
  compared in constant time.
- **Clients**: at most ``max_clients`` websockets at once; one more is refused with HTTP 503.
"""

from __future__ import annotations

import hmac
import ipaddress
import socket
from collections.abc import Iterable
from dataclasses import dataclass, field
from urllib.parse import urlsplit

from aiohttp import web

from mission.monitor import DEFAULT_MAX_CLIENTS, TOKEN_ENV

__all__ = ["DEFAULT_MAX_CLIENTS", "TOKEN_ENV", "Guard"]
TOKEN_COOKIE = "circumnav_monitor_token"


def _host_name(host_header: str) -> str | None:
    """The host part of a Host header value (``name``, ``name:port``, ``[v6]:port``), lower case."""
    try:
        parts = urlsplit(f"//{host_header}")
        _ = parts.port  # a malformed port raises
    except ValueError:
        return None
    return (parts.hostname or "").lower() or None


def _is_ip(name: str) -> bool:
    try:
        ipaddress.ip_address(name)
    except ValueError:
        return False
    return True


@dataclass
class Guard:
    """The monitor's access rules; :meth:`middleware` applies them to every request."""

    allowed_hosts: Iterable[str] = ()
    token: str | None = None
    max_clients: int = DEFAULT_MAX_CLIENTS
    clients: int = 0
    _names: set[str] = field(default_factory=set, init=False)

    def __post_init__(self):
        self._names = {"localhost", socket.gethostname().lower(), *(h.lower() for h in self.allowed_hosts)}
        if self.token == "":
            self.token = None

    def host_allowed(self, host_header: str | None) -> bool:
        name = _host_name(host_header or "")
        return name is not None and (_is_ip(name) or name in self._names or name.endswith(".localhost"))

    def origin_allowed(self, origin: str | None, host_header: str | None) -> bool:
        """No Origin (not a browser's cross-origin request), or one naming this very server."""
        if origin is None:
            return True
        parts = urlsplit(origin)
        return parts.scheme in ("http", "https") and parts.netloc.lower() == (host_header or "").lower()

    def token_given(self, request: web.Request) -> str | None:
        auth = request.headers.get("Authorization", "")
        if auth.startswith("Bearer "):
            return auth[len("Bearer ") :]
        return request.query.get("token") or request.cookies.get(TOKEN_COOKIE)

    def token_ok(self, request: web.Request) -> bool:
        if self.token is None:
            return True
        given = self.token_given(request)
        return given is not None and hmac.compare_digest(given.encode(), self.token.encode())

    @web.middleware
    async def middleware(self, request: web.Request, handler):
        host = request.headers.get("Host")
        if not self.host_allowed(host):
            raise web.HTTPMisdirectedRequest(text=f"monitor: Host {host!r} is not this server (see --allow-host)\n")
        if not self.origin_allowed(request.headers.get("Origin"), host):
            raise web.HTTPForbidden(text="monitor: cross-origin requests are refused\n")
        if not self.token_ok(request):
            raise web.HTTPUnauthorized(text="monitor: access token required (?token=... or Authorization: Bearer)\n")
        response = await handler(request)
        if self.token is not None and request.query.get("token") and isinstance(response, web.Response):
            # The page opened with ?token= keeps it for its websocket and assets, never for other sites.
            response.set_cookie(TOKEN_COOKIE, self.token, httponly=True, samesite="Strict")
        return response

    def admit(self) -> None:
        """Count one more websocket client, or refuse it (HTTP 503) past ``max_clients``."""
        if self.clients >= self.max_clients:
            raise web.HTTPServiceUnavailable(
                text=f"monitor: {self.max_clients} pages are open already (--max-clients)\n",
                headers={"Retry-After": "5"},
            )
        self.clients += 1

    def leave(self) -> None:
        self.clients -= 1
