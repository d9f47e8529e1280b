"""The agent's decisions for one aircraft, with no I/O: neighbour bookkeeping and steering.

``AgentCore.step(own, peers)`` is called once per control tick with the aircraft's own
telemetry (vehicle time stamps) and the latest state heard from each peer; it returns
the turn-rate command and everything the flight log and the state message need. All times are
the aircraft's own vehicle clock: a peer's age is measured from the own-clock moment its newest
message was first seen, so a 1.5 s stale timeout means 1.5 simulated seconds at any time scale.

What the core uses is what a real aircraft has: its own telemetry, the out-neighbour's heading
and the bearing to it (from the neighbour's broadcast position), and the target only if it is a
leader (``AgentParams.target_m`` is None for followers).
"""

from __future__ import annotations

import math
import statistics
from collections import deque
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from mission.agent.course_hold import CourseErrorEstimate, steer_held
from mission.agent.demand import follower_demand, leader_demand
from mission.agent.model import (
    FORMATION_TIMEOUT_S,
    HOLDDOWN_S,
    STALE_TIMEOUT_S,
    AgentParams,
    Command,
    OwnState,
    PeerState,
    params_from_plan,
)
from mission.agent.neighbours import NEAREST, Choice, Peer, choose_nearest, choose_nearest_connected
from mission.agent.safehold import SafeHold, hold_turn_rate
from mission.agent.snapshot_tree import snapshot_tree_edge
from mission.guidance import angles
from mission.guidance.leader import PHASE_JOIN
from mission.guidance.rebind import scalar
from vehicles import limits

# The data types live in mission.agent.model; they are importable from here as before.
__all__ = [
    "FORMATION_TIMEOUT_S",
    "HOLDDOWN_S",
    "STALE_TIMEOUT_S",
    "AgentCore",
    "AgentParams",
    "Command",
    "OwnState",
    "PeerState",
    "params_from_plan",
]

# The guidance's own functions, run on this aircraft's plain floats (mission.guidance.rebind):
# numpy ufuncs on scalars were most of the control step's CPU.
saturate = scalar(angles.saturate)
bank_from_turn_rate = scalar(limits.bank_from_turn_rate)

# The clock offset from relay times: the median of the last HEARD_LAGS states of a peer (2 s at
# 20 Hz), once MIN_HEARD_LAGS are in; a few late ticks among them move it by nothing.
HEARD_LAGS = 41
MIN_HEARD_LAGS = 5
# ... and only while it is within this many control periods of the least-lag estimate (the phase
# between the two vehicles' telemetry, under a period, plus late ticks of ours, a period or two).
RELAY_AGREEMENT_PERIODS = 5.0


@dataclass
class _Seen:
    seq: int
    at_s: float  # own vehicle time when this seq was first seen
    nonce: int = 0
    time_s: float = -math.inf  # the peer's own stamp of that seq


class _Fresh(Mapping):
    """The peers heard from within the stale timeout at one tick, judged when asked: a follower
    flying on its out-neighbour asks about that one alone; choosing a neighbour lists them all."""

    __slots__ = ("_peers", "_seen", "_now_s", "_stale_s", "_own")

    def __init__(self, peers: Mapping[int, PeerState], seen: dict, now_s: float, stale_s: float, own: int):
        self._peers, self._seen, self._now_s, self._stale_s, self._own = peers, seen, now_s, stale_s, own

    def __getitem__(self, pid: int) -> PeerState:
        seen = self._seen.get(pid)
        if pid == self._own or seen is None or self._now_s - seen.at_s > self._stale_s:
            raise KeyError(pid)
        return self._peers[pid]

    def __iter__(self):
        return (pid for pid in self._peers if pid in self)

    def __len__(self) -> int:
        return sum(1 for _ in self)


@dataclass
class _Selection:
    neighbour: int | None = None
    dropped_at_s: float = -math.inf
    waiting_since_s: float | None = None
    no_path_since_s: float | None = None
    last_why: str = ""


class AgentCore:
    """Decision logic of one aircraft's agent. One instance per aircraft; call :meth:`step`."""

    def __init__(self, params: AgentParams):
        self.p = params
        self._seen: dict[int, _Seen] = {}
        self._start_s: float | None = None
        self._formed = params.is_leader
        self._sel = _Selection()
        self._phase = PHASE_JOIN
        self._heard_ever: set[int] = set()
        # First heard positions: the formation snapshot. Vehicles that start together (mission
        # swarm holds each clock until arming) then all choose from the same positions, the
        # planner's t = 0 ones, whatever the order in which the agents came up. Positions given
        # to seed_formation (exchanged before arming) take precedence over the first heard here.
        self._first_xy: dict[int, tuple[float, float]] = {}
        self._ever_committed = False
        self._seeded = False
        self._tree_edge: int | None = None  # our edge of the seeded snapshot's tree (None: no tree)
        self._tree_patient = True  # the tree's wait has not timed out: it is still what we wait on
        self._tree_patience_s = params.order_timeout_s  # grows with our depth in the tree (seed_formation)
        self._offset: dict[int, float] = {}  # least own - peer stamp seen (no relay times to go by)
        self._heard_lags: dict[int, deque] = {}  # own time the peer's state was relayed - its stamp
        self._hold = SafeHold(timeout_s=params.hold_timeout_s)
        self._course = CourseErrorEstimate()  # the course hold's error, from the GPS course (ground mode)

    # -- bookkeeping ----------------------------------------------------------------------------

    @property
    def out_neighbour(self) -> int | None:
        return self._sel.neighbour

    @property
    def waiting_on(self) -> int | None:
        """The one aircraft whose state our choice waits for: our edge of the formation
        snapshot's tree, until we first commit or the tree's wait (``order_timeout_s`` +
        ``tree_level_s`` per level of our depth) is over. None: we have an out-neighbour, or
        choosing one needs every aircraft's state."""
        if self._sel.neighbour is not None or self._ever_committed or not self._tree_patient:
            return None
        return self._tree_edge

    @property
    def tree_edge(self) -> int | None:
        """Our out-neighbour in the seeded snapshot's tree (None: no tree; see seed_formation)."""
        return self._tree_edge

    def seed_formation(self, positions: Mapping[int, tuple[float, float]]) -> None:
        """Take ``positions`` (id -> (x, y), own included) as the formation snapshot: where each
        aircraft was before any of them moved. Call before the first :meth:`step`."""
        if self._start_s is not None:
            raise ValueError("seed_formation after the first step: the snapshot is already taken")
        seeded = {int(pid): (float(x), float(y)) for pid, (x, y) in positions.items()}
        bad = sorted(pid for pid, xy in seeded.items() if not all(map(math.isfinite, xy)))
        if bad:
            raise ValueError(f"seed_formation: non-finite start position of aircraft {bad}")
        self._first_xy.update(seeded)
        # Heard in the exchange: a follower that then listens to its tree edge alone may not hear
        # the others again before it chooses (one that did not wait here for the formation timeout).
        self._heard_ever.update(pid for pid in seeded if pid != self.p.id)
        self._seeded = bool(positions)
        self._tree_edge, depth = snapshot_tree_edge(self.p, seeded)
        self._tree_patience_s = self.p.order_timeout_s + depth * self.p.tree_level_s

    def _forget_clock(self, pid: int) -> None:
        self._offset.pop(pid, None)
        self._heard_lags.pop(pid, None)

    def _clock_offset(self, pid: int, default: float) -> float:
        """Own clock minus peer ``pid``'s (own seconds), as far as it is known; ``default`` if not.

        With relay times (the runner's ``heard_own_s``): the median of ``own time when its state
        passed the router - its stamp``. That is the offset plus the sender's few milliseconds of
        publishing, whatever the two vehicles' telemetry phases, and a tick of ours run late (its
        own sample older than the neighbour's state) is one sample of the window, not the new
        value. Without them, the least ``own stamp - peer stamp`` seen: exact when the two sample
        on the same instant (vehicles on one grid), but one late tick of ours under any other
        phase lowers it for good (the neighbour is then extrapolated too far ahead)."""
        lags = self._heard_lags.get(pid)
        least = self._offset.get(pid)
        if lags is not None and len(lags) >= MIN_HEARD_LAGS and least is not None:
            relayed = statistics.median(lags)
            # The two agree within a period or two whatever the phases. Further apart, the relay
            # stamps are not to be trusted (a router's clock off: NTP down across hosts; a sender
            # stamping its own samples): extrapolating by them would put the neighbour where it is
            # not, by their error times its speed; the stamps alone bound the error to the phase.
            if abs(relayed - least) <= RELAY_AGREEMENT_PERIODS / self.p.rate_hz:
                return relayed
        return default if least is None else least

    def _fresh(
        self,
        peers: Mapping[int, PeerState],
        now_s: float,
        heard_own_s: Mapping[int, float] | None = None,
        changed: Iterable[int] | None = None,
    ) -> Mapping[int, PeerState]:
        # The per-peer bookkeeping, for the peers whose state may have changed since the last tick
        # (``changed``; None: every one). A follower flying on its out-neighbour hears only that
        # one, so at N = 50 this was 49 unchanged peers looked at on every tick.
        for pid in peers.keys() if changed is None else changed:
            st = peers.get(pid)
            if pid == self.p.id or st is None:
                continue
            seen = self._seen.get(pid)
            if seen is None:
                seen = self._seen[pid] = _Seen(st.seq, now_s, st.nonce, st.time_s)
                self._heard_ever.add(pid)
                self._first_xy.setdefault(pid, (st.x_m, st.y_m))
                running = False
            elif st.seq != seen.seq or st.nonce != seen.nonce:
                # The clock offset is learnt only from a stamp later than the one before: a clock
                # standing still (a vehicle held before arming, its state republished during the
                # formation exchange) has no offset to ours, and its stamp, heard as we start,
                # would fix the minimum below any lag the peer has in flight.
                running = st.time_s > seen.time_s
                if st.nonce != seen.nonce or st.time_s < seen.time_s - self.p.stale_s:
                    # A restart the bus adopted (a new session, or a clock that went back): what
                    # was learnt of this peer's clock is void, never extrapolate with it.
                    self._forget_clock(pid)
                    running = False
                seen.seq, seen.at_s, seen.nonce, seen.time_s = st.seq, now_s, st.nonce, st.time_s
            else:
                running = False
            if running:
                # Peer clock offset (own - peer) plus the least latency seen: constant while both
                # clocks run at the same rate, so the minimum converges on it.
                lag = now_s - st.time_s
                self._offset[pid] = min(self._offset.get(pid, lag), lag)
                heard = heard_own_s.get(pid) if heard_own_s else None
                if heard is not None:
                    lags = self._heard_lags.get(pid)
                    if lags is None:
                        lags = self._heard_lags[pid] = deque(maxlen=HEARD_LAGS)
                    lags.append(heard - st.time_s)
        # Every peer heard now is in _seen, so only a longer _seen holds some that left.
        if len(self._seen) > len(peers) - (self.p.id in peers):
            for pid in [pid for pid in self._seen if pid not in peers]:
                del self._seen[pid]  # left the bus (liveliness lost): forget its clock
                self._forget_clock(pid)
        return _Fresh(peers, self._seen, now_s, self.p.stale_s, self.p.id)

    def _hops_root(self, fresh: Mapping[int, PeerState]) -> tuple[int | None, int | None]:
        if self.p.is_leader:
            return 0, self.p.id
        j = self._sel.neighbour
        st = fresh.get(j) if j is not None else None
        if st is None or st.hops is None:
            return None, None
        return st.hops + 1, st.root_leader

    # -- neighbour selection --------------------------------------------------------------------

    def _drop(self, now_s: float, why: str, events: list[str]) -> None:
        events.append(f"dropped out-neighbour {self._sel.neighbour}: {why}")
        self._sel = _Selection(neighbour=None, dropped_at_s=now_s)

    def _supervise(
        self, fresh: Mapping[int, PeerState], peers: Mapping[int, PeerState], now_s: float, events: list[str]
    ) -> None:
        j = self._sel.neighbour
        if j is None:
            return
        if j not in peers:
            self._drop(now_s, "it left the bus (liveliness lost)", events)
            return
        if j not in fresh:
            age = now_s - self._seen[j].at_s
            self._drop(now_s, f"stale: no state for {age:.2f} s (timeout {self.p.stale_s:g} s)", events)
            return
        if self.p.graph == NEAREST:
            return
        hops, _ = self._hops_root(fresh)
        if hops is not None and hops > len(self.p.order):
            self._drop(now_s, f"loop: hops to a leader grew to {hops}", events)
            return
        if hops is None:
            if self._sel.no_path_since_s is None:
                self._sel.no_path_since_s = now_s
            elif now_s - self._sel.no_path_since_s > self.p.stale_s:
                self._drop(now_s, f"it has had no path to a leader for {self.p.stale_s:g} s", events)
        else:
            self._sel.no_path_since_s = None

    def _select(self, own: OwnState, fresh: Mapping[int, PeerState], now_s: float, events: list[str]) -> None:
        if self._sel.neighbour is not None or self.p.is_leader:
            return
        if not self._formed:
            if set(self.p.order) - {self.p.id} <= self._heard_ever:
                self._formed = True
                events.append("formation: heard every aircraft of the scenario")
            elif self._start_s is not None and now_s - self._start_s >= self.p.formation_timeout_s:
                missing = sorted(set(self.p.order) - {self.p.id} - self._heard_ever)
                self._formed = True
                events.append(f"formation: timed out after {self.p.formation_timeout_s:g} s; not heard: {missing}")
            else:
                return
        if now_s - self._sel.dropped_at_s < self.p.holddown_s:
            return  # let our old in-neighbours see that we have no path before we pick (no loops)
        snapshot = not self._ever_committed
        if self.p.fixed_out is not None:
            if self.p.fixed_out in fresh:
                self._commit(self.p.fixed_out, "out_neighbour fixed in the scenario", now_s, events)
            return
        tree = None
        if self.p.graph != NEAREST:
            if self._sel.waiting_since_s is None:
                self._sel.waiting_since_s = now_s
            waited = now_s - self._sel.waiting_since_s
            # The tree is waited on for longer than the order: it grows a level a round, and a
            # round is a couple of control periods of bus latency (measured at N = 50: 21 levels
            # in ~2.5 s), so an edge deep in it is connected well after the order timeout.
            self._tree_patient = self._tree_patient and waited < self._tree_patience_s
            tree = self._tree_edge if snapshot and self._tree_patient else None
        if tree is not None:
            choice = self._tree_choice(tree, fresh)  # needs the tree edge's state alone
        else:
            me_xy = self._first_xy[self.p.id] if snapshot else (own.x_m, own.y_m)
            me = Peer(self.p.id, self.p.role, *me_xy, None, None)
            view = {
                pid: Peer(pid, s.role, *(self._first_xy[pid] if snapshot else (s.x_m, s.y_m)), s.hops, s.out_neighbour)
                for pid, s in fresh.items()
            }
            if self.p.graph == NEAREST:
                choice = choose_nearest(me, view, self.p.sense, self.p.order)
            else:
                patient = waited < self.p.order_timeout_s
                choice = choose_nearest_connected(me, view, self.p.sense, self.p.order, wait_for_order=patient)
                if not patient and choice.neighbour is not None:
                    choice = Choice(
                        choice.neighbour,
                        choice.distance_m,
                        choice.why + f" (order wait timed out after {waited:.3g} s)",
                    )
        if choice.neighbour is None:
            if choice.why != self._sel.last_why:
                events.append(f"no out-neighbour yet: {choice.why}")
                self._sel.last_why = choice.why
            return
        self._commit(choice.neighbour, choice.why, now_s, events)

    def _tree_choice(self, j: int, fresh: Mapping[int, PeerState]) -> Choice:
        """Take ``j``, our edge of the snapshot's tree, once it has a path to a leader."""
        (xa, ya), (xb, yb) = self._first_xy[self.p.id], self._first_xy[j]
        d = math.hypot(xa - xb, ya - yb)
        st = fresh.get(j)
        if st is not None and st.hops is not None:
            return Choice(j, d, f"nearest-connected tree of the formation snapshot ({d:.1f} m)")
        return Choice(None, d, f"waiting: {j}, our edge of the formation snapshot's tree, has no path to a leader yet")

    def _commit(self, j: int, why: str, now_s: float, events: list[str]) -> None:
        source = "start positions exchanged before arming" if self._seeded else "first heard positions"
        snapshot = "" if self._ever_committed else f" [formation snapshot: {source}]"
        events.append(f"out-neighbour {j}: {why}{snapshot}")
        self._sel = _Selection(neighbour=j)
        self._ever_committed = True

    # -- steering -------------------------------------------------------------------------------

    @property
    def course_error_rad(self) -> float:
        """The course hold's current error estimate (rad; 0 outside ground mode in wind)."""
        return self._course.error_rad

    def not_flown(self) -> None:
        """The last command was not sent (another flight mode, a lost link): the course hold starts again."""
        self._course.reset()

    def step(
        self,
        own: OwnState,
        peers: Mapping[int, PeerState],
        heard_own_s: Mapping[int, float] | None = None,
        changed: Iterable[int] | None = None,
    ) -> Command:
        """One control tick at own vehicle time ``own.time_s``; ``peers`` = latest state per peer id;
        ``heard_own_s`` (optional, per peer id): our own clock's time when that state passed its
        router, from the bus's relay time stamps (see ``_clock_offset``). ``changed`` (optional):
        the peers whose state may differ from the last step's (at least every one that does);
        None: any may."""
        now = own.time_s
        if self._start_s is None:
            self._start_s = now
            self._first_xy.setdefault(self.p.id, (own.x_m, own.y_m))
        events: list[str] = []
        fresh = self._fresh(peers, now, heard_own_s, changed)
        if not self.p.is_leader:
            self._supervise(fresh, peers, now, events)
            self._select(own, fresh, now, events)
        nb = fresh.get(self._sel.neighbour) if self._sel.neighbour is not None else None
        phase = None
        if self.p.is_leader:
            self._phase, demand = leader_demand(self.p, self._phase, own)
            phase = self._phase
        elif nb is not None:
            # the neighbour's state's age on our clock (its stamp is on its own)
            demand = follower_demand(
                self.p, own, nb, max(0.0, now - nb.time_s - self._clock_offset(nb.id, now - nb.time_s))
            )
        elif self._ever_committed:
            demand = hold_turn_rate(self.p.u_min, self.p.u_max)  # neighbour lost: orbit, never fly away
        else:
            demand = 0.0  # formation (the first fraction of a second): wings level
        if not self.p.is_leader:
            why = (
                f"out-neighbour {self._sel.neighbour}"
                if nb is not None
                else f"no valid out-neighbour; hearing {sorted(fresh)}"
            )
            events += self._hold.update(now, nb is None and self._ever_committed, why)
        u = float(saturate(demand, self.p.u_min, self.p.u_max))
        saturated = u != demand or (self.p.is_leader and (u <= self.p.u_min or u >= self.p.u_max))
        hops, root = self._hops_root(fresh)
        bank, airspeed, course_error = float(bank_from_turn_rate(u, own.speed_mps)), None, None
        # In a safe hold or once handed over the aircraft flies a plain orbit: no course hold.
        w = steer_held(self.p.wind, self._course, own, u, plain=self._hold.holding or self._hold.handed_over)
        if w is not None:
            bank, airspeed, saturated = w.bank_rad, w.airspeed_mps, saturated or w.saturated
            course_error = w.course_error_rad
        return Command(
            time_s=now,
            u_cmd=u,
            u_demand=demand,
            bank_rad=bank,
            airspeed_mps=airspeed,
            course_error_rad=course_error,
            saturated=saturated,
            out_neighbour=self._sel.neighbour,
            hops=hops,
            root_leader=root,
            neighbour_time_s=None if nb is None else nb.time_s,
            neighbour_seq=None if nb is None else nb.seq,
            phase=phase,
            events=tuple(events),
            steer=not self._hold.handed_over,
        )
