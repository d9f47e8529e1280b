"""Is an aircraft id already flying on the swarm bus? Asked before an agent touches its vehicle.

A second agent for one aircraft must be refused before it sends a single command (docs/guides/safety.md), so
the question is put on its own short-lived session: the agent's real session declares its
presence only once its vehicle is ready (``mission swarm`` waits on that), which is too late for
this check. Best effort, like any liveliness check: two agents started in the same instant can
both pass it; the vehicle's steering ownership is the second line.
"""

from __future__ import annotations

import zenoh

from mission.bus import BusConfig, session_config
from mission.bus.config import zenoh_error_text
from mission.bus.presence import token_holder_proven
from mission.bus.trust import load_trust
from mission.errors import BusError

PRESENCE_QUERY_TIMEOUT_S = 2.0


def id_present(config: BusConfig, aircraft_id: int, timeout_s: float = PRESENCE_QUERY_TIMEOUT_S) -> bool:
    """True if some session on ``config``'s swarm holds ``aircraft_id``'s liveliness token and,
    on a signed bus (``config.trust_dir``), proves to be that aircraft (mission.bus.presence): a
    token anyone could declare must not keep the real aircraft from starting."""
    verifier = None if config.trust_dir is None else load_trust(config.trust_dir).verifier()
    try:
        session = zenoh.open(session_config(config))
    except zenoh.ZError as exc:
        raise BusError(
            f"cannot join swarm bus {config.swarm!r} ({', '.join(config.connect) or 'default endpoint'}): "
            f"{zenoh_error_text(exc)}"
        ) from None
    try:
        replies = session.liveliness().get(config.keys.alive(aircraft_id), timeout=timeout_s)
        if not any(reply.ok is not None for reply in replies):
            return False
        return verifier is None or token_holder_proven(session, config.keys, verifier, aircraft_id)
    except zenoh.ZError as exc:
        raise BusError(f"swarm bus {config.swarm!r}: presence query failed: {zenoh_error_text(exc)}") from None
    finally:
        session.close()
