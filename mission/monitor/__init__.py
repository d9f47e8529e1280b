"""`mission monitor`: a read-only swarm bus subscriber and a live web page of the swarm.

``view`` (pure: rows, expectations, alerts), ``geometry`` (pure: circles of curvature),
``feed`` (the bus session in a thread), ``server`` (aiohttp: page, assets, websocket),
``guard`` (who may read it: Host, Origin, token, client cap),
``static/`` (the page itself, plain JS + SVG, shipped as package data).
"""

# Here, not in ``guard``, so `mission --help` need not import aiohttp for them.
TOKEN_ENV = "CIRCUMNAV_MONITOR_TOKEN"
DEFAULT_MAX_CLIENTS = 16
