"""The swarm bus key space, defined once.

Every key lives under ``circumnav/<swarm>/``; one swarm name separates independent swarms on a
shared zenoh network (and is what an access-control rule would match on):

- ``circumnav/<swarm>/<id>/state``  state messages of aircraft ``id`` (put)
- ``circumnav/<swarm>/<id>/alive``  liveliness token of aircraft ``id`` (presence)
- ``circumnav/<swarm>/<id>/event``  event messages of aircraft ``id`` (put; for ground stations)
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from mission.errors import BusError

ROOT = "circumnav"
ID_MIN = 1
ID_MAX = 250  # also the MAVLink system id range the stack uses

# A swarm name is one key chunk: no '/', and none of zenoh's wildcard or verbatim characters.
_SWARM_RE = re.compile(r"^[A-Za-z0-9_.-]{1,64}$")


def check_aircraft_id(aircraft_id: object, what: str = "aircraft id") -> int:
    """Return ``aircraft_id`` if it is an int in 1..250, else raise BusError naming ``what``."""
    if isinstance(aircraft_id, bool) or not isinstance(aircraft_id, int) or not ID_MIN <= aircraft_id <= ID_MAX:
        raise BusError(f"{what} must be an integer in {ID_MIN}..{ID_MAX}, got {aircraft_id!r}")
    return aircraft_id


@dataclass(frozen=True)
class KeySpace:
    """Key expressions of one swarm. ``KeySpace("default").state(3) == "circumnav/default/3/state"``."""

    swarm: str = "default"

    def __post_init__(self) -> None:
        if not isinstance(self.swarm, str) or not _SWARM_RE.match(self.swarm):
            raise BusError(
                f"swarm name {self.swarm!r} is not valid: use 1-64 of A-Z a-z 0-9 _ . - (it becomes one key chunk)"
            )

    @property
    def prefix(self) -> str:
        return f"{ROOT}/{self.swarm}"

    def state(self, aircraft_id: int) -> str:
        return f"{self.prefix}/{check_aircraft_id(aircraft_id)}/state"

    def alive(self, aircraft_id: int) -> str:
        return f"{self.prefix}/{check_aircraft_id(aircraft_id)}/alive"

    def event(self, aircraft_id: int) -> str:
        return f"{self.prefix}/{check_aircraft_id(aircraft_id)}/event"

    @property
    def all_events(self) -> str:
        return f"{self.prefix}/*/event"

    @property
    def all_states(self) -> str:
        return f"{self.prefix}/*/state"

    @property
    def all_alive(self) -> str:
        return f"{self.prefix}/*/alive"

    def id_of(self, key: str, leaf: str) -> int | None:
        """Aircraft id in ``key`` if it is ``<prefix>/<id>/<leaf>`` with a canonical id, else None.

        Canonical means decimal without sign or leading zeros, so that exactly one key names each
        aircraft (``007`` or ``+7`` would otherwise alias ``7``).
        """
        head = self.prefix + "/"
        tail = "/" + leaf
        if not (key.startswith(head) and key.endswith(tail)):
            return None
        chunk = key[len(head) : len(key) - len(tail)]
        if not chunk.isdigit() or not chunk.isascii() or (len(chunk) > 1 and chunk[0] == "0") or len(chunk) > 3:
            return None
        value = int(chunk)
        return value if ID_MIN <= value <= ID_MAX else None
