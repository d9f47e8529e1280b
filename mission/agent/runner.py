"""The agent's I/O loop: vehicle link in and out, swarm bus in and out, logs. Decisions live in
:mod:`mission.agent.core`; nothing here decides anything.

Timing (:mod:`mission.agent.ticks`): control ticks are multiples of ``1/rate_hz`` on the *vehicle's* clock. The loop
blocks on the next telemetry sample, runs one tick when the sample's stamp reaches the next tick,
and counts a tick as missed when it was skipped (no sample in time, or we were too slow) or
when a newer sample had already arrived before our setpoint went out.
"""

from __future__ import annotations

import contextlib
import logging
import math
import threading
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from mission.agent.clock_rate import ClockRate
from mission.agent.core import AgentCore, Command, OwnState, PeerState
from mission.agent.flightlog import FlightLog
from mission.agent.handover import Handover
from mission.agent.override import PilotWatch
from mission.agent.ticks import next_tick
from mission.bus import StateMessage
from mission.errors import BusError, LinkLost, LinkTimeout

if TYPE_CHECKING:
    from mission.bus import SwarmBus
    from mission.bus.event import EventKind
    from mission.bus.message import Role
    from mission.link.base import VehicleLink, VehicleState

# Airspeed setpoints of the ground-speed hold (docs/guides/wind.md), per vehicle second at most.
AIRSPEED_SETPOINT_HZ = 2.0

_log = logging.getLogger("mission.agent")  # no handler set: WARNING lines go to stderr as they are


@dataclass
class LoopStats:
    ticks: int = 0
    missed: int = 0
    skipped: int = 0
    late: int = 0

    @property
    def met_fraction(self) -> float:
        due = self.ticks + self.skipped
        return 1.0 if due == 0 else (due - self.missed) / due


def peer_state(msg: StateMessage) -> PeerState:
    return PeerState(
        msg.id,
        msg.role,
        msg.time_s,
        msg.x_m,
        msg.y_m,
        msg.gamma_rad,
        msg.speed_mps,
        msg.turn_rate_radps,
        msg.out_neighbour,
        msg.hops,
        msg.root_leader,
        msg.seq,
        msg.nonce,
        msg.course_rad,
        msg.ground_speed_mps,
    )


def heard_own_times(
    latest, own_t: float, own_utc: float, rate: float | None, only: Iterable[int] | None = None
) -> dict[int, float] | None:
    """Per peer (of ``only``, if given): our vehicle clock's time when its latest state passed its
    first router (``Heard.relayed_utc``), from our own sample (stamp ``own_t``, taken in at Unix
    time ``own_utc``) and our clock's ``rate``; None while the rate is unknown. The router's clock
    and ours are the same on one host, NTP-close across hosts (docs/guides/hosts-and-faults.md)."""
    if rate is None:
        return None
    heard = latest.items() if only is None else ((pid, latest[pid]) for pid in only if pid in latest)
    return {pid: own_t - rate * (own_utc - h.relayed_utc) for pid, h in heard if h.relayed_utc is not None}


class PeerMessages(Mapping):
    """The bus's latest ``Heard`` per peer seen as the core's ``PeerState`` per peer: the
    ``StateMessage`` has every ``PeerState`` field, so it is handed over as it is, and only the
    peers the core asks about are looked at (a follower on its neighbour asks about one of 49)."""

    __slots__ = ("_latest",)

    def __init__(self, latest: Mapping):
        self._latest = latest

    def __getitem__(self, pid: int) -> StateMessage:
        return self._latest[pid].msg

    def __iter__(self):
        return iter(self._latest)

    def __len__(self) -> int:
        return len(self._latest)


def own_state(st: VehicleState) -> OwnState:
    """The guidance's view of a vehicle state (a ``VehicleState``)."""
    x, y, _ = st.position_enu_m
    # Dubins heading = direction of motion: the course from GLOBAL_POSITION_INT velocity is from the
    # same instant as the position, while ATTITUDE yaw may be a stream period older.
    return OwnState(
        st.time_s, x, y, st.course_rad, st.airspeed_mps, st.turn_rate_radps, st.groundspeed_mps, st.gamma_rad
    )


def state_message(
    aircraft_id: int,
    role: Role,
    st: VehicleState,
    own: OwnState,
    out: int | None,
    hops: int | None,
    root: int | None,
    override: bool,
    autopilot: str = "",
) -> StateMessage:
    """This aircraft's state on the bus: the vehicle state ``st`` as guidance sees it (``own``)."""
    return StateMessage(
        id=aircraft_id,
        role=role,
        time_s=st.time_s,
        x_m=own.x_m,
        y_m=own.y_m,
        lat_deg=st.lat_deg,
        lon_deg=st.lon_deg,
        alt_m=st.alt_m,
        gamma_rad=own.gamma_rad,
        speed_mps=st.airspeed_mps,
        turn_rate_radps=st.turn_rate_radps,
        out_neighbour=out,
        hops=hops,
        root_leader=root,
        pilot_override=override,
        course_rad=own.gamma_rad,
        ground_speed_mps=st.groundspeed_mps,
        mode=st.mode[:16],
        autopilot=autopilot,
    )


def tick_record(
    st: VehicleState, own: OwnState, cmd: Command, wake: float, sent: float, late: bool, skipped: int, override: bool
) -> dict:
    """One tick's line of the flight log (``FlightLog.tick``): what was sensed, decided and sent."""
    x, y, z = st.position_enu_m
    return {
        "t": st.time_s,
        "wall": wake,
        "sent": sent,
        "utc": time.time(),  # comparable across hosts (NTP), unlike "wall" (this host's monotonic)
        "x": x,
        "y": y,
        "z": z,
        "gamma": own.gamma_rad,
        "speed": st.airspeed_mps,
        "u": st.turn_rate_radps,
        "u_cmd": cmd.u_cmd,
        "u_dem": cmd.u_demand,
        "bank": cmd.bank_rad,
        "sat": cmd.saturated,
        "out": cmd.out_neighbour,
        "hops": cmd.hops,
        "root": cmd.root_leader,
        "nbr_t": cmd.neighbour_time_s,
        "nbr_seq": cmd.neighbour_seq,
        "phase": cmd.phase,
        "ce": cmd.course_error_rad,
        "late": late,
        "skipped": skipped,
        "override": override,
    }


class AgentRunner:
    """Runs one aircraft: ``link`` (a connected, GUIDED ``VehicleLink``), ``bus`` (an open
    ``SwarmBus`` for this id), ``core``, ``log``. :meth:`run` returns when ``stop`` is set."""

    def __init__(
        self,
        core: AgentCore,
        link: VehicleLink,
        bus: SwarmBus,
        log: FlightLog,
        speed_mps: float,
        on_guided_again: Callable[[], None] | None = None,
        handover: Handover | None = None,
    ):
        """``on_guided_again()``: called (not waited for) when the vehicle is back in GUIDED after
        a pilot override: entering GUIDED reset its GUIDED target, which the agent sets again."""
        self.on_guided_again = on_guided_again
        self.handover = handover  # the long safe hold's hand-over and take-back (mission.agent.handover)
        self.core = core
        self.link = link
        self.bus = bus
        self.log = log
        self.speed_mps = speed_mps
        self.stats = LoopStats()
        self._tick_index: int | None = None
        self._tick_t: float | None = None  # vehicle time of the sample that ran the last tick
        self.last_time_s = 0.0
        self.watch = PilotWatch(getattr(link, "steer_mode", "GUIDED"))
        self.autopilot = getattr(getattr(link, "profile", None), "name", "")  # shown on the bus
        self.stop_reason: str | None = None  # why run() ended on its own (the vehicle was disarmed)
        self._heartbeats_at_start = 0
        self.link_lost_since: float | None = None  # wall time the vehicle link was lost, None = up
        self.lost_report_every_s = 5.0
        self._lost_reported = 0.0
        self._statustexts_seen = 0
        self.clock_rate = ClockRate()
        self._ticked = False  # a tick has run: the bus's changed set is ours to take
        self._airspeed_sent = (-math.inf, math.nan)  # (vehicle time, m/s) of the last airspeed setpoint

    def run(self, stop: threading.Event, max_wall_s: float = math.inf) -> LoopStats:
        # A link that can be read on this thread (MavlinkVehicleLink.inline) is, while we fly: one
        # thread wakes per telemetry datagram instead of its receive thread and then this one.
        inline = getattr(self.link, "inline", None)
        with inline() if callable(inline) else contextlib.nullcontext():
            return self._run(stop, max_wall_s)

    def _run(self, stop: threading.Event, max_wall_s: float) -> LoopStats:
        # The first tick is on a sample taken in after the loop began: the one held from before
        # it (taken in while arming and setting speed and altitude, ~0.1 s of vehicle time earlier
        # on a busy machine) is stale, and ticking on it made the next sample look like skipped
        # ticks (one to three for most of 50 agents starting at once).
        held = self.link.state()
        last_t = None if held is None else held.time_s
        deadline = time.monotonic() + max_wall_s
        self._heartbeats_at_start = self.link.heartbeat_count
        _, self._statustexts_seen = self.link.statustexts_since(0)
        while not stop.is_set() and time.monotonic() < deadline and self.stop_reason is None:
            try:
                st = self.link.wait_state(newer_than_s=last_t, timeout_s=0.5)
            except (LinkTimeout, LinkLost):
                try:
                    self.link.check()
                except LinkLost as exc:
                    self._vehicle_lost(str(exc))
                    stop.wait(0.2)  # wait_state raises at once while the link is lost: pace the retries
                continue
            wake, wake_utc = time.monotonic(), time.time()
            if self.link_lost_since is not None:
                self.log.event(st.time_s, f"vehicle link back after {wake - self.link_lost_since:.1f} s (wall)")
                self.link_lost_since = None
            last_t = self.last_time_s = st.time_s
            self.clock_rate.update(st.time_s, wake_utc)
            k = next_tick(self._tick_index, self._tick_t, st.time_s, self.core.p.rate_hz)
            if k is None:
                continue  # a sample between ticks
            self._tick_t = st.time_s
            skipped = 0 if self._tick_index is None else k - self._tick_index - 1
            self._tick_index = k
            self._tick(st, wake, skipped, wake_utc)
        return self.stats

    def _vehicle_lost(self, why: str) -> None:
        """The vehicle stopped answering: keep listening (the link keeps sending its heartbeats, so
        a vehicle that comes back on the same address is picked up) and say so, now and then."""
        now = time.monotonic()
        if self.link_lost_since is None:
            self.core.not_flown()
            self.link_lost_since = self._lost_reported = now
            self.log.event(self.last_time_s, f"vehicle link lost: {why}; retrying")
            _log.warning(f"mission start: aircraft {self.core.p.id}: vehicle link lost ({why}); retrying")
        elif now - self._lost_reported >= self.lost_report_every_s:
            self._lost_reported = now
            _log.warning(
                f"mission start: aircraft {self.core.p.id}: still no vehicle after {now - self.link_lost_since:.0f} s; retrying"
            )

    def _send_airspeed(self, now_s: float, speed_mps: float) -> None:
        """The ground-speed hold's setpoint (ground mode in wind): at most AIRSPEED_SETPOINT_HZ, and
        only when it moved, so a serial link carries ~2 small commands a second, not 20."""
        last_t, last_v = self._airspeed_sent
        if now_s - last_t < 1.0 / AIRSPEED_SETPOINT_HZ or (abs(speed_mps - last_v) < 0.1 and now_s - last_t < 2.0):
            return
        hold = self.core.p.wind
        self.link.send_airspeed(speed_mps, hold.rate_max_mps2 if hold is not None else 0.0)
        self._airspeed_sent = (now_s, speed_mps)

    def _announce(self, kind: EventKind, text: str, time_s: float) -> None:
        """Tell ground stations (the bus's event key) what the flight log just recorded; an event
        that cannot go out is logged, never raised: steering does not depend on it."""
        try:
            self.bus.publish_event(kind, text, time_s)
        except BusError as exc:
            self.log.event(time_s, f"event not published: {exc}")

    def _tick(self, st: VehicleState, wake: float, skipped: int, wake_utc: float) -> None:
        self.bus.poll(own_time_s=st.time_s)  # peers' clocks are judged against ours
        latest = self.bus.latest_all()
        # Only the peers heard (or gone) since the last tick can have news for the core; on the
        # first tick, any can (the bus heard them before the loop ran).
        changed = self.bus.take_changed() if self._ticked else None
        self._ticked = True
        own = own_state(st)
        heard = heard_own_times(latest, st.time_s, wake_utc, self.clock_rate.rate, only=changed)
        cmd = self.core.step(own, PeerMessages(latest), heard, changed=changed)
        # The pilot wins: out of GUIDED (anyone else's doing) no setpoint goes out, and nothing
        # here ever switches the vehicle back; disarmed ends the flight.
        verdict = self.watch.update(st.mode, st.armed, confirmed=st.heartbeat_seq > self._heartbeats_at_start)
        if verdict.event is not None:
            self.log.event(st.time_s, verdict.event, mode=st.mode)
            self._announce("mode", verdict.event, st.time_s)
            if verdict.steer and self.on_guided_again is not None:
                self.on_guided_again()
        if verdict.stop:
            self.stop_reason = verdict.event
        if self.handover is not None:
            self.handover.update(cmd.steer, self.watch)
        if verdict.steer and cmd.steer:
            self.link.send_bank(cmd.bank_rad)
            if cmd.airspeed_mps is not None:
                self._send_airspeed(st.time_s, cmd.airspeed_mps)
        else:
            self.core.not_flown()
            self.link.keep_alive(cmd.bank_rad, st.time_s)  # PX4: OFFBOARD stays selectable (never flown here)
        sent = time.monotonic()
        # What the vehicle says (failsafes, fence, someone else owning the steering) goes into our
        # log too, so an incident reads from the aircraft's side and ours in one place.
        texts, self._statustexts_seen = self.link.statustexts_since(self._statustexts_seen)
        for text in texts:
            self.log.event(st.time_s, f"vehicle says: {text}")
            self._announce("vehicle", text, st.time_s)
        newer = self.link.state()
        late = newer is not None and newer.time_s > st.time_s
        waiting_on = self.core.waiting_on if cmd.out_neighbour is None else None
        self.bus.follow(cmd.out_neighbour if waiting_on is None else waiting_on)
        # Choosing an out-neighbour needs every aircraft's state, steering only the out-neighbour's
        # (docs/guides/guidance.md), and hearing all N - 1 aircraft on every tick is most of an agent's cost in a
        # large swarm (at N = 50: 49 samples a tick, ~2/3 of its CPU with zenoh's share). So a
        # follower hears everyone while it has no out-neighbour (forming; after a drop, the
        # hold-down lets it hear everyone again before it chooses) and only its out-neighbour
        # once that one's own subscription delivers; a leader steers by the target alone. A
        # follower that waits on its edge of the formation snapshot's tree needs that one only:
        # forming, all 49 followers hearing everyone was ~1 s of 50 x 43 samples a tick.
        needs_everyone = cmd.out_neighbour is None and waiting_on is None
        self.bus.listen_wide(not self.core.p.is_leader and (needs_everyone or not self.bus.followed_heard))
        self.bus.publish_state(
            state_message(
                self.core.p.id, self.core.p.role, st, own, cmd.out_neighbour, cmd.hops, cmd.root_leader,
                self.watch.overridden, self.autopilot,
            )
        )  # fmt: skip
        s = self.stats
        s.ticks += 1
        s.skipped += skipped
        s.late += late
        s.missed += skipped + late
        for text in cmd.events:
            self.log.event(st.time_s, text)
            self._announce("agent", text, st.time_s)
        self.log.tick(tick_record(st, own, cmd, wake, sent, late, skipped, self.watch.overridden))
        self.log.bus(st.time_s, self.bus.stats)
