"""Which ``tcpin`` clients keep their slot (``vehicles.mavlink_io.Channel`` serves at most
``MAX_TCP_CLIENTS``).

Only valid frames keep a slot, never bytes alone: a client that trickles a byte a second is as
idle as a silent one. A client has ``TCP_FIRST_FRAME_S`` after it connects to send its first
valid frame. At the cap a newcomer is let in when someone should give way: with signing on, the
least recently heard client that never sent a signed frame (a station without the key watches
while there is room, and never keeps out one with it); then one silent ``idle_evict_s``.
"""

import socket

from vehicles.transport.bounds import TCP_FIRST_FRAME_S


class TcpSlots:
    def __init__(self, idle_evict_s: float):
        self.idle_evict_s = idle_evict_s
        self.awaiting: dict[socket.socket, float] = {}  # accepted, no valid frame yet -> when (monotonic)
        self.heard: dict[socket.socket, float] = {}  # -> its last valid frame (monotonic)
        self.trusted: set[socket.socket] = set()  # sent a proven frame (signed, where signing is on)

    def accepted(self, sock: socket.socket, now: float) -> None:
        self.awaiting[sock] = now

    def framed(self, sock: socket.socket, proven: bool, now: float) -> None:
        """``sock`` sent a valid frame (``proven``: signed, where signing is on)."""
        self.heard[sock] = now
        self.awaiting.pop(sock, None)
        if proven:
            self.trusted.add(sock)

    def frameless(self, now: float) -> list[socket.socket]:
        """Clients whose first valid frame is overdue: their slots are to be reclaimed."""
        return [s for s, since in tuple(self.awaiting.items()) if now - since > TCP_FIRST_FRAME_S]

    def give_way(self, now: float, signing_on: bool) -> tuple[socket.socket, str] | None:
        """The client to close for a newcomer at the cap, and the counter to count it under
        (after the frameless ones are gone); None: every slot is held by a live client."""
        if signing_on:
            unproven = [(t, s) for s, t in tuple(self.heard.items()) if s not in self.trusted]
            if unproven:
                return min(unproven, key=lambda ts: ts[0])[1], "tcp_evicted_unsigned"
        if not self.heard:
            return None
        sock, last = min(tuple(self.heard.items()), key=lambda kv: kv[1])
        if now - last < self.idle_evict_s:
            return None
        return sock, "tcp_evicted"

    def forget(self, sock: socket.socket) -> None:
        self.awaiting.pop(sock, None)
        self.heard.pop(sock, None)
        self.trusted.discard(sock)
