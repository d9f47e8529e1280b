"""The formation exchange: every aircraft's start position, heard before any of them moves.

A follower under the ``nearest`` rules picks its out-neighbour from a snapshot of the swarm's
positions (``AgentCore``). Taken from the first states heard in flight, the snapshot depended on
start-up timing: an agent publishes at its first tick, after its vehicle is armed and flying,
and one that came up a tenth of a wall second late (a busy machine, at 3x) was 26 m further on at
87 m/s; in Case 2 that made aircraft 5 choose 2 instead of leader 6, which the plan chose from
the t = 0 positions.

So, once every aircraft is on the bus and before arming, each agent publishes its vehicle's state
as it stands (held at its start by ``mission swarm``, or wherever a real aircraft is) and waits
until it has heard every aircraft's. Samples of one sender arrive in order, and no aircraft arms
before every session is on the bus (presence is declared after the subscriptions), so the first
state heard from each aircraft is its pre-arm one, whoever arms first.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from mission.agent.core import AgentParams
from mission.agent.runner import own_state, state_message

if TYPE_CHECKING:
    from mission.bus import SwarmBus
    from mission.link.base import VehicleLink

FORMATION_EXCHANGE_S = 5.0  # wall seconds to hear everyone's start once all are on the bus
PUBLISH_PERIOD_S = 0.05  # the held state again every 50 ms wall (a sample lost on the way is resent)
POLL_PERIOD_S = 0.002


@dataclass(frozen=True)
class Exchanged:
    """What the exchange heard: ``positions`` id -> (x, y) in the scenario's ENU frame, own
    included; ``missing``: the scenario's aircraft not heard before the timeout; ``elapsed_s``:
    how long the exchange took (wall)."""

    positions: dict[int, tuple[float, float]]
    missing: tuple[int, ...]
    elapsed_s: float = 0.0


def exchange_start_positions(
    link: VehicleLink, bus: SwarmBus, params: AgentParams, ids: Iterable[int], timeout_s: float
) -> Exchanged:
    """Publish this aircraft's current state on ``bus`` (an open ``SwarmBus``) every
    ``PUBLISH_PERIOD_S`` and collect the first state heard from each of ``ids``; returns when all
    are heard or after ``timeout_s`` (then ``missing`` says who was not). ``link`` is the
    connected vehicle link (its latest telemetry is the state published)."""
    st = link.state() or link.wait_state(timeout_s=max(timeout_s, 0.1))
    own = own_state(st)
    positions = {params.id: (own.x_m, own.y_m)}
    wanted = set(ids) | {params.id}
    leader = params.is_leader
    start = time.monotonic()
    deadline = start + timeout_s
    next_publish = 0.0
    while True:
        now = time.monotonic()
        if now >= next_publish:
            st = link.state() or st
            held = state_message(
                params.id, params.role, st, own_state(st), None, 0 if leader else None, params.id if leader else None,
                False,
            )  # fmt: skip
            bus.publish_state(held)
            next_publish = now + PUBLISH_PERIOD_S
        # Without our own time: held clocks stand still, and a lag learnt from two stamps that
        # both stand at 0 would make a peer that arms before us look like a clock jump.
        bus.poll()
        for pid, heard in bus.first_heard_all().items():
            if pid in wanted:
                positions.setdefault(pid, (heard.msg.x_m, heard.msg.y_m))
        missing = tuple(sorted(wanted - positions.keys()))
        if not missing or now >= deadline:
            # Once more before we go: the last of us to come up may otherwise have published only
            # once, and a receiver that missed it would take its first state in flight instead.
            bus.publish_state(held)
            return Exchanged(positions, missing, now - start)
        time.sleep(POLL_PERIOD_S)
