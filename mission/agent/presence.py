"""Is an aircraft id already flying on the swarm bus? Asked before an agent touches its vehicle.

A second agent for one aircraft must be refused before it sends a single command (SPEC §11), so
the question is put on its own short-lived session: the agent's real session declares its
presence only once its vehicle is ready (``mission swarm`` waits on that), which is too late for
this check. Best effort, like any liveliness check: two agents started in the same instant can
both pass it; the vehicle's steering ownership is the second line.
"""

from __future__ import annotations

import zenoh

from mission.bus import BusConfig, session_config
from mission.bus.config import zenoh_error_text
from mission.errors import BusError

PRESENCE_QUERY_TIMEOUT_S = 2.0


def id_present(config: BusConfig, aircraft_id: int, timeout_s: float = PRESENCE_QUERY_TIMEOUT_S) -> bool:
    """True if some session on ``config``'s swarm holds ``aircraft_id``'s liveliness token."""
    try:
        session = zenoh.open(session_config(config))
    except zenoh.ZError as exc:
        raise BusError(
            f"cannot join swarm bus {config.swarm!r} ({', '.join(config.connect) or 'default endpoint'}): "
            f"{zenoh_error_text(exc)}"
        ) from None
    try:
        replies = session.liveliness().get(config.keys.alive(aircraft_id), timeout=timeout_s)
        return any(reply.ok is not None for reply in replies)
    except zenoh.ZError as exc:
        raise BusError(f"swarm bus {config.swarm!r}: presence query failed: {zenoh_error_text(exc)}") from None
    finally:
        session.close()
