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
  A restart (a new nonce, a clock jump, or a seq that went back) is adopted only when
  :data:`CONFIRM` consecutive messages agree with each other and none of the old session came
  in between: one injected message changes nothing, a real restart costs ``CONFIRM - 1``
  messages. Adopting increments the sender's ``epoch`` so the agent forgets the peer's clock
  offset: a jumped clock is never fed to the neighbour extrapolation.

Limits (no substitute for the authenticated bus): a spoofer that sees the traffic can send
messages that follow the genuine ones within the slack, and one that floods a sender's key with
a consistent fake session outvotes it. The access-control list of ``mission.bus.secure`` is what
stops a session that is not the aircraft from putting on its key at all.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import msgspec

from mission.bus.message import DropReason, StateMessage

CONFIRM = 3  # consecutive agreeing messages that make a restart real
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


class Sessions:
    """Per-sender session bookkeeping (see the module docstring). ``policy`` None: no motion
    bound (the seq and clock rules still hold)."""

    def __init__(self, policy: Plausibility | None = None, clock_slack_s: float | None = None):
        self.policy = policy
        self.slack_s = (
            clock_slack_s if clock_slack_s is not None else (policy.clock_slack_s if policy else CLOCK_SLACK_S)
        )
        self._current: dict[int, Mark] = {}
        self._candidate: dict[int, tuple[Mark, int]] = {}
        self.epoch: dict[int, int] = {}
        self.restarts = 0

    def forget(self, aircraft_id: int) -> None:
        self._current.pop(aircraft_id, None)
        self._candidate.pop(aircraft_id, None)

    def _follows(self, prev: Mark, msg: StateMessage, heard_s: float, own_s: float | None) -> DropReason | None:
        """Why ``msg`` (same nonce, higher seq) cannot follow ``prev``, or None."""
        if msg.seq - prev.seq > SEQ_GAP_FREE + SEQ_RATE_MAX * max(0.0, heard_s - prev.heard_s):
            return DropReason.SEQ_JUMP
        dt = msg.time_s - prev.time_s
        if dt < -self.slack_s:
            return DropReason.CLOCK_JUMP
        if own_s is not None and prev.lag_s is not None and own_s - msg.time_s < prev.lag_s - self.slack_s:
            return DropReason.CLOCK_JUMP  # ahead of the time elapsed here
        if self.policy is not None:
            reach = self.policy.max_speed_mps.get(msg.id, math.inf) * max(dt, 0.0) + self.policy.position_slack_m
            if math.hypot(msg.x_m - prev.x_m, msg.y_m - prev.y_m) > reach:
                return DropReason.IMPLAUSIBLE_MOTION
        return None

    def check(self, msg: StateMessage, heard_s: float, own_s: float | None, echo: bool = False):
        """Verdict on one decoded message: ``("accept", None)``, ``("duplicate", None)`` or
        ``("drop", reason)``. ``echo``: the sample came through a second subscription, so an
        older seq of the current session is an expected copy."""
        i = msg.id
        cur = self._current.get(i)
        if cur is None:
            self._adopt(msg, heard_s, own_s, restart=False)
            return "accept", None
        if msg.nonce == cur.nonce:
            if msg.seq == cur.seq or (echo and msg.seq < cur.seq):
                return "duplicate", None
            reason = DropReason.OUT_OF_ORDER if msg.seq < cur.seq else self._follows(cur, msg, heard_s, own_s)
            if reason is None:
                self._current[i] = cur.then(msg, heard_s, own_s)
                self._candidate.pop(i, None)
                return "accept", None
        else:
            reason = DropReason.NEW_SESSION
        return self._candidate_step(msg, heard_s, own_s, reason)

    def _candidate_step(self, msg, heard_s, own_s, reason):
        held = self._candidate.get(msg.id)
        count = 1
        if held is not None:
            mark, n = held
            if msg.nonce == mark.nonce and msg.seq > mark.seq and self._follows(mark, msg, heard_s, own_s) is None:
                count = n + 1
        if count >= CONFIRM:
            self._adopt(msg, heard_s, own_s, restart=True)
            return "accept", None
        prev = held[0] if held is not None and count > 1 else None
        self._candidate[msg.id] = (prev.then(msg, heard_s, own_s) if prev else Mark.first(msg, heard_s, own_s), count)
        return "drop", reason

    def _adopt(self, msg, heard_s, own_s, restart: bool) -> None:
        self._current[msg.id] = Mark.first(msg, heard_s, own_s)
        self._candidate.pop(msg.id, None)
        self.epoch[msg.id] = self.epoch.get(msg.id, 0) + 1
        self.restarts += restart
