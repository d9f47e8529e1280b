"""Plausible messages only: what a state message may say, and what may follow what a sender said.

Two layers, both pure (no zenoh, no clocks of their own; times are passed in):

- :class:`Plausibility`, from the scenario: the sender and the aircraft it names must be in the
  scenario with the scenario's role, and its speed and turn rate must be within a generous
  factor of the scenario's (far outside = not a real aircraft of this swarm).
- :class:`Sessions`: each sender's messages carry a random session ``nonce`` and a ``seq``
  counting within it. A message is news only if it plausibly follows the last accepted one of
  the same session: seq not far ahead of what the sender can have sent since (``2**63-1`` from
  a spoofer must not silence anyone), its clock neither going backwards nor ahead of the time
  elapsed at the receiver, no jump in position. Anything else is either a spoof or a restart.
  A new nonce (a restart) is adopted only when :data:`CONFIRM` consecutive messages of it
  follow each other (counted per nonce: another session's messages in between reset nothing)
  *and* the current session has stopped: it has been quiet for :data:`QUIET_S`, or it has said
  nothing for the :data:`CARRY_ON_SPAN_S` the new one has been speaking and the new one carries
  on from it (vehicle clock and position: an agent restarted on a flying vehicle). While the
  current session keeps talking, no other session replaces it, however many messages it sends;
  of a session that ended, nothing it had sent is taken again (a replayed recording). Adopting increments the sender's ``epoch`` so the agent
  forgets the peer's clock offset: a jumped clock is never fed to the neighbour extrapolation.

Limits on an open bus: a spoofer that sees the traffic can send messages that follow the genuine
ones within the slack (copying the nonce), and one heard before the genuine sender, or while it
is silent for QUIET_S, takes its place. The signed bus (``mission.bus.signing``) is what stops a
session that is not the aircraft's: there, only the aircraft's own key makes a session at all.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import msgspec

from mission.bus.message import DropReason, StateMessage

CONFIRM = 3  # consecutive agreeing messages that make a restart real
# Wall seconds without a message of the current session after which another (confirmed) session
# may replace it even if it does not carry on from it (a restart with a new vehicle clock). An
# agent's restart takes longer than this; a spoofer cannot make a live sender quiet.
QUIET_S = 1.0
# Wall seconds a new session carrying on from the current one (same clock and place) must have
# spoken for, with the current one silent all along, before it replaces it: longer than any gap
# between a live sender's messages, so that a burst slipped in between two of them never does.
CARRY_ON_SPAN_S = 0.5
CANDIDATES_MAX = 4  # sessions per sender held as candidates at once (a flood of nonces evicts its own)
ENDED_MAX = 16  # ended sessions per sender remembered with their last seq (what they had sent is a recording)
SEQ_GAP_FREE = 64  # seq may always advance this much (messages lost on the way)
SEQ_RATE_MAX = 10_000.0  # ... plus this many per wall second elapsed: no sender of ours is faster
SPEED_FACTOR = 3.0  # speed above factor x the scenario's (+ margin) is not an aircraft of the swarm
SPEED_MARGIN_MPS = 10.0
TURN_FACTOR = 3.0
TURN_MARGIN_RADPS = 0.2
POSITION_SLACK_M = 50.0  # position change allowed beyond max speed x elapsed sender time
CLOCK_SLACK_S = 1.0  # vehicle seconds a sender's clock may run ahead of / back from its history


@dataclass(frozen=True)
class Plausibility:
    """Limits from the scenario. ``roles[id]`` is the scenario's role of each aircraft; the speed
    and turn-rate bounds are per aircraft. ``clock_slack_s`` in vehicle seconds."""

    roles: Mapping[int, str]
    max_speed_mps: Mapping[int, float]
    max_turn_rate_radps: Mapping[int, float]
    clock_slack_s: float = CLOCK_SLACK_S
    position_slack_m: float = POSITION_SLACK_M

    @classmethod
    def from_scenario(cls, scenario, clock_slack_s: float = CLOCK_SLACK_S) -> Plausibility:
        roles, speed, turn = {}, {}, {}
        for v in scenario.vehicles:
            roles[v.id] = v.role
            speed[v.id] = SPEED_FACTOR * v.speed_mps + SPEED_MARGIN_MPS
            turn[v.id] = TURN_FACTOR * max(abs(u) for u in v.turn_rate_limits) + TURN_MARGIN_RADPS
        return cls(roles, speed, turn, clock_slack_s)

    def check(self, msg: StateMessage) -> DropReason | None:
        """Why ``msg`` cannot be a state of this scenario's swarm, or None."""
        role = self.roles.get(msg.id)
        if role is None:
            return DropReason.UNKNOWN_ID
        for named in (msg.out_neighbour, msg.root_leader):
            if named is not None and named not in self.roles:
                return DropReason.UNKNOWN_ID
        if msg.role != role or (msg.root_leader is not None and self.roles[msg.root_leader] != "leader"):
            return DropReason.WRONG_ROLE
        if msg.speed_mps > self.max_speed_mps[msg.id] or abs(msg.turn_rate_radps) > self.max_turn_rate_radps[msg.id]:
            return DropReason.IMPLAUSIBLE_MOTION
        return None


class Mark(msgspec.Struct, frozen=True, gc=False):
    """A sender's message as remembered: ``heard_s`` this process's monotonic clock, ``own_s``
    the receiver's vehicle clock when heard (None if unknown), ``lag_s`` the least
    ``own_s - time_s`` of the session (its clock offset plus the least latency; None if unknown),
    learnt only from messages whose stamp advanced: a clock standing still (a vehicle held before
    arming, its state republished in the formation exchange) has no offset to ours, and the lag
    of its stamp would make the sender look far ahead once it flies.
    A msgspec struct, not a dataclass: one is made per sample accepted (~1000/s at N = 50), and a
    frozen dataclass costs ~10x as much to make."""

    nonce: int
    seq: int
    time_s: float
    x_m: float
    y_m: float
    heard_s: float
    own_s: float | None
    lag_s: float | None

    def then(self, msg: StateMessage, heard_s: float, own_s: float | None) -> Mark:
        lag = self.lag_s
        if own_s is not None and msg.time_s > self.time_s:
            here = own_s - msg.time_s
            lag = here if lag is None else min(lag, here)
        return Mark(msg.nonce, msg.seq, msg.time_s, msg.x_m, msg.y_m, heard_s, own_s, lag)

    @staticmethod
    def first(msg: StateMessage, heard_s: float, own_s: float | None) -> Mark:
        # No lag yet: one stamp does not say whether its clock runs.
        return Mark(msg.nonce, msg.seq, msg.time_s, msg.x_m, msg.y_m, heard_s, own_s, None)


class Candidate(msgspec.Struct, frozen=True, gc=False):
    """A session that may be a restart: its first and latest message as marks, and how many of
    its messages in a row followed each other."""

    first: Mark
    last: Mark
    count: int


class Sessions:
    """Per-sender session bookkeeping (see the module docstring). ``policy`` None: no motion
    bound (the seq and clock rules still hold)."""

    def __init__(self, policy: Plausibility | None = None, clock_slack_s: float | None = None, signed: bool = False):
        self.policy = policy
        # On a signed bus nobody else can make a message of the sender's session: one that does
        # not follow the current one is a reordered or replayed copy, never a rival run of it.
        self.signed = signed
        self.slack_s = (
            clock_slack_s if clock_slack_s is not None else (policy.clock_slack_s if policy else CLOCK_SLACK_S)
        )
        self._current: dict[int, Mark] = {}
        # Candidates per sender, by nonce: a message of one session never resets another's count.
        self._candidates: dict[int, dict[int, Candidate]] = {}
        # Sessions that ended here (replaced by another, or forgotten when their sender's presence
        # ended), with the last seq accepted: the same session may come back and carry on (a
        # router restart hides a live sender for a moment; a spoofer on an open bus displaced it),
        # but what it had sent already is a recording now.
        self._ended: dict[int, dict[int, int]] = {}
        self.epoch: dict[int, int] = {}
        self.restarts = 0

    def forget(self, aircraft_id: int) -> None:
        """The sender left (its presence ended): its next session starts afresh. Its session is
        not retired (after a router restart the same one comes back: its presence flickered),
        but only messages newer than the last one accepted are taken from it again."""
        cur = self._current.pop(aircraft_id, None)
        if cur is not None:
            self._end(aircraft_id, cur)
        self._candidates.pop(aircraft_id, None)

    def _end(self, aircraft_id: int, cur: Mark) -> None:
        if cur.nonce == 0:
            return  # a sender without sessions (nonce absent): it restarts at seq 1
        ended = self._ended.setdefault(aircraft_id, {})
        ended.pop(cur.nonce, None)
        ended[cur.nonce] = cur.seq
        if len(ended) > ENDED_MAX:
            del ended[next(iter(ended))]

    def _replayed(self, msg: StateMessage) -> bool:
        """A message of a session this receiver saw end, no newer than the last one it accepted
        from it: a recording, never news."""
        last = self._ended.get(msg.id, {}).get(msg.nonce)
        return last is not None and msg.seq <= last

    def _moves_like(
        self, prev: Mark, aircraft_id: int, time_s: float, x_m: float, y_m: float, own_s
    ) -> DropReason | None:
        """Why a message at (time_s, x_m, y_m) cannot come after ``prev`` in vehicle time and
        space, or None: its clock neither back nor ahead of the time elapsed here, no jump."""
        dt = time_s - prev.time_s
        if dt < -self.slack_s:
            return DropReason.CLOCK_JUMP
        if own_s is not None and prev.lag_s is not None and own_s - time_s < prev.lag_s - self.slack_s:
            return DropReason.CLOCK_JUMP  # ahead of the time elapsed here
        if self.policy is not None:
            reach = self.policy.max_speed_mps.get(aircraft_id, math.inf) * max(dt, 0.0) + self.policy.position_slack_m
            if math.hypot(x_m - prev.x_m, y_m - prev.y_m) > reach:
                return DropReason.IMPLAUSIBLE_MOTION
        return None

    def _follows(self, prev: Mark, msg: StateMessage, heard_s: float, own_s: float | None) -> DropReason | None:
        """Why ``msg`` (same nonce, higher seq) cannot follow ``prev``, or None."""
        if msg.seq - prev.seq > SEQ_GAP_FREE + SEQ_RATE_MAX * max(0.0, heard_s - prev.heard_s):
            return DropReason.SEQ_JUMP
        return self._moves_like(prev, msg.id, msg.time_s, msg.x_m, msg.y_m, own_s)

    def check(self, msg: StateMessage, heard_s: float, own_s: float | None, echo: bool = False):
        """Verdict on one decoded message: ``("accept", None)``, ``("duplicate", None)`` or
        ``("drop", reason)``. ``echo``: the sample came through a second subscription, so an
        older seq of the current session is an expected copy."""
        i = msg.id
        cur = self._current.get(i)
        if cur is None:
            if self._replayed(msg):
                return "drop", DropReason.REPLAY
            self._ended.get(i, {}).pop(msg.nonce, None)
            self._adopt(msg, heard_s, own_s, restart=False)
            return "accept", None
        if msg.nonce != cur.nonce:
            if self._replayed(msg):
                return "drop", DropReason.REPLAY
            return self._candidate_step(msg, heard_s, own_s, cur)
        if msg.seq == cur.seq or (echo and msg.seq < cur.seq):
            return "duplicate", None
        reason = DropReason.OUT_OF_ORDER if msg.seq < cur.seq else self._follows(cur, msg, heard_s, own_s)
        if reason is not None:
            if self.signed:
                return "drop", reason
            # Not news in the current session, but perhaps the genuine one of its nonce (the
            # current one a message injected with its nonce): a candidate like any other.
            return self._candidate_step(msg, heard_s, own_s, cur, reason)
        self._current[i] = cur.then(msg, heard_s, own_s)
        return "accept", None

    def _candidate_step(
        self, msg: StateMessage, heard_s: float, own_s: float | None, cur: Mark, reason=DropReason.NEW_SESSION
    ):
        held = self._candidates.setdefault(msg.id, {})
        cand = held.pop(msg.nonce, None)
        if cand is not None and msg.seq > cand.last.seq and self._follows(cand.last, msg, heard_s, own_s) is None:
            cand = Candidate(cand.first, cand.last.then(msg, heard_s, own_s), cand.count + 1)
        else:
            mark = Mark.first(msg, heard_s, own_s)
            cand = Candidate(mark, mark, 1)
        held[msg.nonce] = cand  # (re)inserted last: the oldest candidate is evicted first
        if len(held) > CANDIDATES_MAX:
            del held[next(iter(held))]
        if cand.count >= CONFIRM and self._may_replace(msg.id, cur, cand, heard_s):
            if msg.nonce != cur.nonce:
                self._end(msg.id, cur)
            self._adopt(msg, heard_s, own_s, restart=True)
            return "accept", None
        return "drop", reason

    def _may_replace(self, aircraft_id: int, cur: Mark, cand: Candidate, heard_s: float) -> bool:
        """May ``cand`` (confirmed) replace the current session? Only if the current one has gone
        quiet for QUIET_S, or it has said nothing for the CARRY_ON_SPAN_S the candidate has been
        speaking and the candidate carries on where it left off (same vehicle clock and place: an
        agent restarted on a flying vehicle). Two sessions talking at once are one genuine and
        one not: the one this receiver has been following wins."""
        if heard_s - cur.heard_s >= QUIET_S:
            return True
        first = cand.first
        if first.nonce == cur.nonce:
            # The current session's own nonce (the current state one injected with it): the run
            # that has the floor since it began is the sender's.
            return cur.heard_s <= first.heard_s
        spoken_alone = cur.heard_s <= first.heard_s and cand.last.heard_s - first.heard_s >= CARRY_ON_SPAN_S
        return spoken_alone and (
            self._moves_like(cur, aircraft_id, first.time_s, first.x_m, first.y_m, first.own_s) is None
        )

    def _adopt(self, msg, heard_s, own_s, restart: bool) -> None:
        self._current[msg.id] = Mark.first(msg, heard_s, own_s)
        self._candidates.pop(msg.id, None)
        self.epoch[msg.id] = self.epoch.get(msg.id, 0) + 1
        self.restarts += restart
