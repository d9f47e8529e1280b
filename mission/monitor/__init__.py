"""`mission monitor`: a read-only swarm bus subscriber and a live web page of the swarm.

``view`` (pure: rows, expectations, alerts), ``geometry`` (pure: circles of curvature),
``feed`` (the bus session in a thread), ``server`` (aiohttp: page, assets, websocket),
``static/`` (the page itself, plain JS + SVG, shipped as package data).
"""
