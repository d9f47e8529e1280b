"""Who a ``udpin`` link sends to (``vehicles.mavlink_io.Channel``).

A source address is free to forge, so hearing from one proves nothing: answering every source
would reflect telemetry at whoever a spoofed datagram names. So:

- a source becomes a telemetry destination only with a proven frame (decoded, and signed where
  signing is on), and stays one while it keeps sending them (``timeout_s``);
- a source that sends well-formed frames no signature proves (no key, the wrong key) is owed
  one HEARTBEAT per frame it sent, nothing else: it learns a signed vehicle is there (a station
  with the wrong key can say so), and a forged address gets back one frame per frame, at the
  heartbeat's rate, which is worth reflecting at nobody;
- garbage earns nothing. Both tables are LRU-bounded (``MAX_UDP_DESTINATIONS``).

An agent's link receives on one thread and sends on another: the sending side reads the tables
through a snapshot (``tuple()`` of a dict view runs in C, under the GIL, in one go), because a
receive moves entries and an OrderedDict iterated meanwhile raises.
"""

from vehicles.transport.bounds import MAX_UDP_DESTINATIONS, BoundedLru


class UdpPeers:
    def __init__(self, timeout_s: float, cap: int = MAX_UDP_DESTINATIONS):
        self.timeout_s = timeout_s
        self.heard = BoundedLru(cap)  # source -> its last proven frame (monotonic)
        self.owed = BoundedLru(cap)  # source -> True: owed the next HEARTBEAT

    def proven(self, peer, now: float) -> None:
        self.heard.touch(peer, now)

    def unproven(self, peer) -> None:
        self.owed.touch(peer, True)

    def any_live(self, now: float) -> bool:
        return bool(self.owed) or any(now - t < self.timeout_s for t in tuple(self.heard.values()))

    def live(self, now: float) -> list:
        """The telemetry destinations now."""
        return [p for p, t in tuple(self.heard.items()) if now - t < self.timeout_s]

    def take_owed(self, now: float) -> list:
        """The sources owed a HEARTBEAT that are not destinations anyway; they are paid by this."""
        out = [p for p in tuple(self.owed) if now - self.heard.get(p, now - self.timeout_s) >= self.timeout_s]
        self.owed.clear()
        return out
