"""Telemetry stream scheduling for one link: which messages are due now, and when the next one is.

Streams run on simulated time (SPEC §9) and keep their phase, but never queue a burst after a
stall. While the clock is held (``hold_until_armed``) they run on the wall clock instead, so a
ground station keeps seeing the waiting aircraft. Heartbeats go out once per simulated second
but at least once per wall second, so link-loss detection never depends on the time scale.
"""

import math
from dataclasses import dataclass, field

from vehicles.mavlink_profile import DEFAULT_STREAM_HZ

from .params import MAX_STREAM_HZ

MIN_INTERVAL_S = 1.0 / MAX_STREAM_HZ
MAX_INTERVAL_S = 60.0


def capped_interval_s(interval_s: float) -> float:
    """A requested stream interval within [1/50 s, 60 s]; 0 (off) stays 0."""
    if interval_s <= 0.0:
        return 0.0
    return min(max(interval_s, MIN_INTERVAL_S), MAX_INTERVAL_S)


@dataclass
class LinkStreams:
    intervals_s: dict[int, float] = field(default_factory=lambda: {m: 1.0 / hz for m, hz in DEFAULT_STREAM_HZ.items()})
    next_due_s: dict[int, float] = field(default_factory=dict)
    next_heartbeat_s: float = 0.0
    last_heartbeat_wall: float = -math.inf
    held_due_wall: dict[int, float] = field(default_factory=dict)  # msgid -> wall time (while held)

    def set_interval(self, msgid: int, interval_s: float, sim_s: float) -> None:
        """Send ``msgid`` every ``interval_s`` simulated seconds from now on (0: stop)."""
        self.intervals_s[msgid] = capped_interval_s(interval_s)
        self.next_due_s[msgid] = sim_s

    def interval_s(self, msgid: int) -> float:
        return self.intervals_s.get(msgid, 0.0)

    def heartbeat_due(self, sim_s: float, now_wall: float) -> bool:
        return sim_s >= self.next_heartbeat_s or now_wall - self.last_heartbeat_wall >= 1.0

    def heartbeat_sent(self, sim_s: float, now_wall: float) -> None:
        self.next_heartbeat_s = sim_s + 1.0
        self.last_heartbeat_wall = now_wall

    def take_due(self, sim_s: float, now_wall: float, held: bool) -> list[int]:
        """The message ids due now, in stream order; their next sends are scheduled."""
        due_ids = []
        for msgid, interval in self.intervals_s.items():
            if interval <= 0:
                continue
            if held:  # simulated time stands still: stream the initial state on the wall clock
                due = self.held_due_wall.get(msgid, now_wall)
                if now_wall >= due:
                    due_ids.append(msgid)
                    self.held_due_wall[msgid] = max(due + interval, now_wall)
                continue
            due = self.next_due_s.get(msgid, sim_s)
            if sim_s >= due:
                due_ids.append(msgid)
                self.next_due_s[msgid] = max(due + interval, sim_s)  # keep the phase, no burst after a stall
        return due_ids

    def release_hold(self, sim_s: float) -> None:
        """The clock starts: streams go back onto simulated time, all due now."""
        self.held_due_wall.clear()
        self.next_due_s = {msgid: sim_s for msgid in self.next_due_s}
