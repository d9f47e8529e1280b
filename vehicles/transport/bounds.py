"""How much a stranger can make a MAVLink socket remember, and for how long.

Every table keyed by a source address is bounded, because on UDP a source address costs an
attacker nothing (a spoofed datagram) and on TCP a connection costs little. What the numbers
are and why (docs/guides/safety.md, "Bounded sockets"):

- ``MAX_PARSERS``: per-source parsers on one link. A parser holds the source's partial frame and
  sequence; on UDP a datagram is a unit, so losing one costs a counter, nothing more. ArduPilot
  tracks at most 20 (system, component) routes (``MAVLINK_MAX_ROUTES`` in
  ``libraries/GCS_MAVLink/MAVLink_routing.h``); 32 is above that and above ``MAX_TCP_CLIENTS``,
  so a live TCP connection's parser (which may hold half a frame) is never the one evicted.
- ``MAX_UDP_DESTINATIONS``: addresses a ``udpin`` link sends telemetry to. Each costs a
  ``sendto`` per batch on the vehicle's loop; 16 covers a ground station, a companion computer,
  MAVProxy outputs and pre-flight checks with room to spare.
- ``MAX_IGNORED_SOURCES``: addresses an agent remembers having ignored (frames that claimed to
  be its vehicle from elsewhere), for its report.
- ``TCP_FIRST_FRAME_S``: a ``tcpin`` client that has sent no valid frame this long after it
  connected loses its slot (a ground station sends a HEARTBEAT a second; a trickler never sends a
  frame). After its first frame, a client keeps its slot while it keeps sending valid frames.
"""

from collections import OrderedDict

MAX_PARSERS = 32
MAX_UDP_DESTINATIONS = 16
MAX_IGNORED_SOURCES = 64
TCP_FIRST_FRAME_S = 2.0


class BoundedLru(OrderedDict):
    """A dict of at most ``cap`` entries; ``touch`` makes an entry the most recent and evicts
    the least recent beyond the cap (counted in ``evicted``). Plain dict reads work as usual."""

    def __init__(self, cap: int):
        if cap < 1:
            raise ValueError(f"cap must be at least 1, got {cap}")
        super().__init__()
        self.cap = cap
        self.evicted = 0

    def touch(self, key, value) -> None:
        if key not in self:
            while len(self) >= self.cap:  # room first: never over the cap, even for a moment
                self.popitem(last=False)
                self.evicted += 1
        self[key] = value
        self.move_to_end(key)

    def recent(self, key):
        """The value of ``key`` (None if absent), made the most recent."""
        value = self.get(key)
        if value is not None:
            self.move_to_end(key)
        return value
