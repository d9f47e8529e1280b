"""Telemetry stream scheduling for one link: which messages are due now, and when the next one is.

Streams run on simulated time (docs/ARCHITECTURE.md#time), due at whole multiples of their interval (a new or
re-timed stream goes out at once, then on that grid), and never queue a burst after a stall. While the clock is held
(``hold_until_armed``) they run on the wall clock instead, so a ground station keeps seeing the waiting aircraft.
Heartbeats go out once per simulated second but at least once per wall second, so link-loss detection never depends on
the time scale.
"""

import math
from dataclasses import dataclass, field

from vehicles.mavlink_profile import DEFAULT_STREAM_HZ

from .params import MAX_STREAM_HZ

MIN_INTERVAL_S = 1.0 / MAX_STREAM_HZ
MAX_INTERVAL_S = 60.0
# Streams are due at whole multiples of their interval on the simulated clock, so streams of
# commensurate rates go out on the same physics steps, in one datagram (Channel.send_many): the
# 10 Hz defaults had started at the first step and went on their own steps between the agent's
# 20 Hz position and attitude, 30 datagrams (and wake-ups of the agent) a second instead of 20.
# A stream is due this close before its time (the step clock is a sum of 0.02 s steps, the
# multiples are products: they differ in the last bits).
DUE_EPS_S = 1e-6


def next_multiple_s(t_s: float, interval_s: float) -> float:
    """The first whole multiple of ``interval_s`` after ``t_s`` (by more than ``DUE_EPS_S``)."""
    return (math.floor((t_s + DUE_EPS_S) / interval_s) + 1) * interval_s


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

    @classmethod
    def at_rates(cls, stream_hz: dict[int, float]) -> "LinkStreams":
        """A link's schedule for a profile's own default streams (msgid -> Hz)."""
        return cls({m: 1.0 / hz for m, hz in stream_hz.items() if hz > 0})

    def set_interval(self, msgid: int, interval_s: float, sim_s: float) -> None:
        """Send ``msgid`` every ``interval_s`` simulated seconds from now on (0: stop)."""
        self.intervals_s[msgid] = capped_interval_s(interval_s)
        self.next_due_s[msgid] = sim_s

    def interval_s(self, msgid: int) -> float:
        return self.intervals_s.get(msgid, 0.0)

    def heartbeat_due(self, sim_s: float, now_wall: float) -> bool:
        return sim_s >= self.next_heartbeat_s - DUE_EPS_S or now_wall - self.last_heartbeat_wall >= 1.0

    def heartbeat_sent(self, sim_s: float, now_wall: float) -> None:
        self.next_heartbeat_s = next_multiple_s(sim_s, 1.0)  # whole seconds: with the streams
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
            if sim_s >= due - DUE_EPS_S:
                due_ids.append(msgid)
                self.next_due_s[msgid] = next_multiple_s(sim_s, interval)  # on the grid, no burst after a stall
        return due_ids

    def release_hold(self, sim_s: float) -> None:
        """The clock starts: streams go back onto simulated time, all due now."""
        self.held_due_wall.clear()
        self.next_due_s = {msgid: sim_s for msgid in self.next_due_s}
