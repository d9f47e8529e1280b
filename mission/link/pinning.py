"""The link pins its vehicle: whose frames are the vehicle's (see docs/reference/mavlink.md).

It listens only to the vehicle's system id and autopilot component, and only from one address:
the one we send to (``udpout``), else the first address those came from. Frames from anywhere
else that claim to be the vehicle are ignored and counted (``counters["foreign_source"]``,
``ignored_sources``): while ``connect`` runs they make it refuse (two autopilots with one id),
after that they cannot move the agent's state, acknowledge its commands or answer its
parameter reads.
"""

from __future__ import annotations

import time
from typing import Any

from mission.errors import DuplicateSystemId
from vehicles.mavlink_profile import AUTOPILOT_COMPONENT

DUPLICATE_WINDOW_S = 3.0  # a second autopilot heard this recently (wall) while connecting is a duplicate

Address = tuple[Any, ...]  # (host, port), or a serial device's peer


class VehiclePin:
    """Which frames come from the vehicle ``system_id``. ``from_vehicle`` runs on every frame
    without the link's lock; ``admit`` and the state below are taken under it."""

    def __init__(self, system_id: int):
        self.system_id = system_id
        self.pinned: Address | None = None  # the vehicle's address: the first source of its frames
        self.connected = False  # after connect(): other sources are ignored, no longer fatal
        self.ignored_sources: dict[Address, int] = {}  # address -> frames ignored (claimed to be the vehicle)
        self.other_systems: set[int] = set()
        self._autopilot_sources: dict[Address, float] = {}  # while connecting: who claims to be the vehicle

    def from_vehicle(self, msg, counters) -> bool:
        """The frame names our vehicle's system and autopilot component (others are counted)."""
        src = msg.get_srcSystem()
        if src != self.system_id:
            self.other_systems.add(src)
            counters.other_system += 1
            return False
        if msg.get_srcComponent() != AUTOPILOT_COMPONENT:
            counters.count("other_component")
            return False
        return True

    def admit(self, peer: Address, counters) -> bool:
        """A vehicle frame from ``peer`` comes from the pinned address (the first one pins it)."""
        if not self.connected:
            self._autopilot_sources[peer] = time.monotonic()
        if self.pinned is None:
            self.pinned = peer
        elif peer != self.pinned:
            # Someone else claims to be our vehicle (a spoofer, a replay from another port, or a
            # second autopilot with its id): never let it move our state or answer for it.
            counters.count("foreign_source")
            self.ignored_sources[peer] = self.ignored_sources.get(peer, 0) + 1
            return False
        return True

    def recent_sources(self) -> list[Address]:
        """The addresses that claimed to be the vehicle within the duplicate window (under the lock)."""
        now = time.monotonic()
        return [s for s, t in self._autopilot_sources.items() if now - t < DUPLICATE_WINDOW_S]

    @property
    def claimants(self) -> int:
        """How many addresses have claimed to be the vehicle while connecting."""
        return len(self._autopilot_sources)

    @property
    def address(self) -> str:
        """``host:port`` of the pinned address, ``?:?`` before one."""
        return ":".join(str(p) for p in (self.pinned or ("?", "?")))

    def require_unique(self, sources: list[Address], connected: bool, url) -> None:
        """Refuse both when two of ``sources`` answer as the vehicle, unless already ``connected``."""
        if len(sources) > 1 and not connected:
            where = ", ".join(f"{h}:{p}" for h, p in sorted(sources))
            raise DuplicateSystemId(
                f"two autopilots answer as system {self.system_id} on {url} (from {where}); refusing both"
            )
