"""The vehicle-side MAVLink endpoint: an ArduPlane-flavoured autopilot around a physics backend.

This module is the loop, the dispatch and the state; each concern lives in its own module:
the message handlers (:mod:`.messages`), modes and arming (:mod:`.modes`), the command table
(:mod:`.commands`), fence and failsafe decisions (:mod:`.safety`), parameters
(:mod:`.params`), stream scheduling (:mod:`.streams`), telemetry encoders (:mod:`.telemetry`),
peer bookkeeping (:mod:`.peers`) and the autopilot's own navigation (:mod:`.navigation`).
Physics only through ``PhysicsBackend``.

Clocks: physics, streams, stamps and the setpoint timeout run on the scaled clock of SPEC §9;
heartbeats go out once per simulated second but at least once per wall second, so link-loss
detection (wall clock) never depends on the time scale.

``hold_until_armed``: like a SITL aircraft on the ground, the simulated clock and the physics
stand still (at t = 0, the initial state) until the first ARM; heartbeats, commands, parameters
and the telemetry streams (at their rates in wall seconds, all stamped t = 0) carry on, so a
ground station or an agent sees the aircraft waiting where its scenario puts it.
"""

import logging
import math
import select
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from vehicles.backend import BackendState, PhysicsBackend
from vehicles.clock import ScaledClock
from vehicles.errors import VehicleConfigError
from vehicles.geodesy import LocalFrame
from vehicles.mavlink_fastpath import FastPath
from vehicles.mavlink_io import Channel, new_codec
from vehicles.mavlink_profile import (
    AUTOPILOT_COMPONENT,
    DATA_STREAMS,
    DEFAULT_STREAM_HZ,
    FAST_PATH_MESSAGES,
    MODE_NAMES,
    MODES,
    SETPOINT_TIMEOUT_S,
)
from vehicles.mavlink_profile import mavlink as M
from vehicles.tlog import TlogWriter, VehicleClock

from . import messages, modes, telemetry
from .navigation import Navigator
from .params import FENCE_ACTIONS, FS_LONG_ACTIONS, ParamStore, param_specs
from .peers import UNSIGNED_ALLOWED, PeerBook, SteeringOwner, addressed_to_us
from .safety import FailsafeLadder, fence_breach
from .streams import LinkStreams

log = logging.getLogger(__name__)

MAX_LAG_WALL_S = 0.25  # wall time the loop may fall behind before it slips the clock
MAX_SELECT_S = 0.05
FENCE_PERIOD_S = 0.1  # geofence test rate (simulated seconds)
FENCE_ALT_MARGIN_M = 10.0  # an altitude breach with RTL_ALTITUDE -1 returns this far inside
ERRORS_LOGGED_IN_FULL = 20  # unexpected errors logged with a traceback; then one line per 1000
# Parameters a vehicle starts with unless told otherwise (ArduPlane defaults where it has them).
DEFAULT_PARAMS = {
    "RTL_RADIUS": 0.0,
    "RTL_ALTITUDE": -1.0,
    "FS_LONG_TIMEOUT": 20.0,
    "FS_LONG_ACTN": 1.0,
    "FENCE_ENABLE": 0.0,
    "FENCE_TYPE": 3.0,
    "FENCE_RADIUS": 300.0,
    "FENCE_ALT_MIN": -10.0,
    "FENCE_ALT_MAX": 100.0,
    "FENCE_ACTION": 1.0,
    "STEER_OWNER": 0.0,
}


@dataclass
class Link:
    """One MAVLink link of the endpoint: its channel and its stream schedule."""

    index: int
    channel: Channel
    streams: LinkStreams = field(default_factory=LinkStreams)


class VehicleEndpoint:
    """One aircraft behind one or more MAVLink links.

    ``home`` is ``(lat_deg, lon_deg, alt_m)``: RTL's loiter centre and the zero of
    ``relative_alt``. Call ``run(stop_event)`` (blocking) or ``start()``/``stop()`` (thread).
    """

    def __init__(
        self,
        backend: PhysicsBackend,
        *,
        system_id: int,
        urls: list[str],
        home: tuple[float, float, float],
        time_scale: float = 1.0,
        physics_hz: float = 50.0,
        signing_key: bytes | None = None,
        initial_mode: str = "FBWA",
        loiter_radius_m: float = 60.0,
        airspeed_range_mps: tuple[float, float] | None = None,
        hold_until_armed: bool = False,
        initial_params: dict[str, float] | None = None,
        tlog_dir: str | Path | None = None,
    ):
        """``initial_params``: parameter values to start with (e.g. the scenario's ``[safety]``
        as FENCE_*/FS_LONG_*/RTL_*), checked like a PARAM_SET; ``tlog_dir``: write a numbered
        .tlog of every frame there (None: no log)."""
        if not 1 <= system_id <= 250:
            raise VehicleConfigError(f"system_id must be in 1..250, got {system_id}")
        if not urls:
            raise VehicleConfigError("at least one MAVLink URL is needed")
        if initial_mode not in MODES:
            raise VehicleConfigError(f"initial mode {initial_mode!r}: choose from {', '.join(MODES)}")
        self.system_id = system_id
        self.backend = backend
        self.home = tuple(float(v) for v in home)
        self._home_frame = LocalFrame(*self.home)  # the fence is tested in ENU about home
        self.clock = ScaledClock(time_scale, paused=hold_until_armed)
        self.dt_s = 1.0 / physics_hz
        self.signing_key = signing_key
        self.counters: dict[str, int] = {
            "setpoints_applied": 0,
            "setpoints_outside_guided": 0,
            "setpoints_invalid": 0,
            "unsigned_rejected": 0,
            "unsigned_setpoints": 0,
            "setpoint_timeouts": 0,
            "duplicate_system": 0,
            "clock_slips": 0,
            "setpoints_not_owner": 0,
            "commands_refused": 0,
            "params_refused": 0,
            "handler_errors": 0,
            "failsafe_long": 0,
            "fence_breaches": 0,
        }
        self._sim_s = 0.0
        self._state_cache: BackendState | None = backend.state()
        self._mode = MODES[initial_mode]
        self._armed = False
        self._setpoint_active = False
        self._last_setpoint_s = -math.inf
        self._nav = Navigator(backend, self.home, self._state)
        self._peers = PeerBook(system_id)
        self._owner = SteeringOwner(SETPOINT_TIMEOUT_S)
        self._ladder = FailsafeLadder()
        self._breach = None  # the fence breach in force (safety.Breach) or None
        self._breach_time_ms = 0
        self._next_fence_s = 0.0
        self._warned_outside_guided_s = -math.inf
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._boot_unix_s = time.time()

        speed = self._state.airspeed_mps
        lo, hi = airspeed_range_mps or (0.5 * speed, 1.5 * speed)
        self._links: list[Link] = []
        self.tlog: TlogWriter | None = None
        stream_timestamps: dict = {}  # one signing timestamp table for all links and peers
        for index, url in enumerate(urls):
            codec = new_codec(
                system_id,
                AUTOPILOT_COMPONENT,
                signing_key,
                link_id=index,
                allow_unsigned=self._allow_unsigned,
                stream_timestamps=stream_timestamps,
            )
            channel = Channel(url, codec)
            channel.fast_path = FastPath(FAST_PATH_MESSAGES)
            self._links.append(Link(index, channel))
        left_deg, right_deg = (math.degrees(a) for a in backend.physical_bank_limits())
        values = {
            **DEFAULT_PARAMS,
            "SYSID_THISMAV": float(system_id),
            "ROLL_LIM_LFT_DEG": left_deg,
            "ROLL_LIM_RGT_DEG": right_deg,
            "AIRSPEED_CRUISE": speed,
            "AIRSPEED_MIN": lo,
            "AIRSPEED_MAX": hi,
            "WP_LOITER_RAD": float(loiter_radius_m),
        }
        for link in self._links:
            for _stream, (suffix, ids) in DATA_STREAMS.items():
                values[f"SR{link.index}_{suffix}"] = float(round(DEFAULT_STREAM_HZ.get(ids[0], 0.0)))
        self.params = ParamStore(param_specs(len(urls), left_deg, right_deg), values)
        if initial_params:
            reason = self.params.set_many(initial_params)
            if reason is not None:
                self.close()
                raise VehicleConfigError(f"vehicle {system_id} parameters: {reason}")
        if tlog_dir is not None:
            # Stamped like its SYSTEM_TIME: boot epoch + simulated seconds (vehicles.tlog).
            clock = VehicleClock(lambda: self._sim_s, epoch_s=self._boot_unix_s)
            self.tlog = TlogWriter.numbered(tlog_dir, "vehicle", system_id, clock)
            for link in self._links:
                link.channel.recorder = self.tlog
        self.enter_mode(self._mode)

    # --- public: state ----------------------------------------------------------------------
    @property
    def addresses(self) -> list[str]:
        """Where each link listens or sends, e.g. ``['udpin:127.0.0.1:40123']``."""
        return [link.channel.describe() for link in self._links]

    @property
    def mode(self) -> int:
        """ArduPlane custom_mode number."""
        return self._mode

    @property
    def mode_name(self) -> str:
        return MODE_NAMES[self._mode]

    @property
    def armed(self) -> bool:
        return self._armed

    @property
    def held(self) -> bool:
        """True while ``hold_until_armed`` keeps the simulated clock at its start."""
        return self.clock.paused

    @property
    def sim_s(self) -> float:
        return self._sim_s

    @property
    def loitering(self) -> bool:
        """True while the autopilot flies its own loiter (not external setpoints)."""
        return self._mode in modes.SELF_LOITER_MODES or (self._mode == modes.GUIDED and not self._setpoint_active)

    @property
    def steering_owner(self) -> tuple[int, int] | None:
        """``(system, component)`` that owns GUIDED steering now, or None (also the read-only
        parameter STEER_OWNER = sysid*256+compid, which a second agent reads before it steers)."""
        return self._owner.current(self._sim_s)

    @property
    def fence_breached(self) -> bool:
        return self._breach is not None

    def stats(self) -> dict:
        """Endpoint counters plus each link's (``link0_bad_crc`` ...)."""
        out = dict(self.counters)
        out["steering_owner"] = SteeringOwner.code(self.steering_owner)
        for link in self._links:
            for key, value in link.channel.counters.as_dict().items():
                out[f"link{link.index}_{key}"] = value
        out["sim_time_s"] = self._sim_s
        return out

    # --- public: serving --------------------------------------------------------------------
    def run(self, stop: threading.Event | None = None) -> None:
        """Serve until ``stop`` (or ``self.stop()``) is set; closes the sockets on the way out."""
        stop = stop or self._stop
        if self._sim_s == 0.0:
            self.clock.restart()
        loop = _ServeLoop([self])
        try:
            while not stop.is_set() and not self._stop.is_set():
                loop.once()
        finally:
            self.close()

    def start(self) -> "VehicleEndpoint":
        """Serve in a daemon thread (tests, benchmarks)."""
        self._thread = threading.Thread(target=self.run, name=f"vehicle-{self.system_id}", daemon=True)
        self._thread.start()
        return self

    def stop(self, timeout_s: float = 2.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout_s)

    def close(self) -> None:
        for link in self._links:
            link.channel.close()
        if self.tlog is not None:
            self.tlog.close()

    def _unexpected(self, exc: Exception, context: str) -> None:
        """Log an error nothing should have raised, with what caused it, and keep serving."""
        self.counters["handler_errors"] += 1
        n = self.counters["handler_errors"]
        if n <= ERRORS_LOGGED_IN_FULL:
            log.error("vehicle %d: unexpected error %s: %r", self.system_id, context, exc, exc_info=exc)
        elif n % 1000 == 0:
            log.error("vehicle %d: %d unexpected errors so far; latest %s: %r", self.system_id, n, context, exc)

    def sockets(self) -> list:
        """Every socket this endpoint reads (for one ``select`` over many endpoints)."""
        return [s for link in self._links for s in link.channel.sockets()]

    @property
    def reads_on_arrival(self) -> bool:
        """True while held: input is then handled as it arrives (a ground station or an agent
        setting up waits for each answer). A flying vehicle reads its links once per physics
        step, just before the step, as an autopilot's scheduler loop does: what arrived since
        the last step is used by the next one either way, and a thread serving ten vehicles is
        then not woken by each of their setpoints (200 a second)."""
        return self.clock.paused

    def wall_wait_s(self, max_wait_s: float = MAX_SELECT_S) -> float:
        """Wall seconds until the next physics step, capped at ``max_wait_s``.

        Nothing else can be due sooner: streams and heartbeats go out from :meth:`advance` on
        the physics clock (a frame due between two steps goes with the next one). Waiting for a
        stream's own due time instead woke the loop to find nothing to send, again and again
        until the step came: a busy loop for 10 of every 50 ms of a 20 Hz stream on the 50 Hz
        grid, and for good on a link with no peer or a stream turned off (a vehicle waiting for
        its agent spun a whole core). While the clock is held, the cap paces the wall-clock
        streams."""
        return min(max_wait_s, max(0.0, self.clock.wall_delay_s(self._sim_s + self.dt_s)))

    def serve(self, ready) -> None:
        """Read and handle what is waiting on those of ``ready`` that are ours."""
        for link in self._links:
            for sock in link.channel.sockets():
                if sock in ready:
                    for msg, peer in link.channel.receive(sock):
                        try:
                            self._handle(link, msg, peer)
                        except Exception as exc:  # noqa: BLE001  (logged with the message; keep serving)
                            self._unexpected(exc, f"handling {msg} from {peer}")

    def advance(self) -> None:
        """Physics up to the scaled clock's now, then timeouts and due telemetry."""
        try:
            self._advance()
        except Exception as exc:  # noqa: BLE001  (no exception leaves the loop, SPEC §11)
            self._unexpected(exc, "advancing")

    def _advance(self) -> None:
        now = self.clock.now_s()
        if now - self._sim_s > MAX_LAG_WALL_S * self.clock.time_scale:
            self.clock.slip(now - self._sim_s - self.dt_s)
            self.counters["clock_slips"] += 1
            now = self.clock.now_s()
        stepped = False
        while self._sim_s + self.dt_s <= now:
            self._nav.step(self._mode, self.loitering, self._sim_s, self._read_state, self.params)
            self.backend.step(self.dt_s)
            self._sim_s += self.dt_s
            stepped = True
        if stepped:
            self._state_cache = None
            self._check_setpoint_timeout()
            self._check_failsafe_long()
            self._check_fence()
            self._check_owner()
        self._send_due()

    @property
    def _state(self) -> BackendState:
        """The backend's state after the last physics step, read when first needed after it: the
        telemetry (20 Hz), the fence (10 Hz) and loiter navigation read it, the 50 Hz physics
        steps between them do not (a mock's geodetic conversion at every step was a seventh of
        a shared vehicle process)."""
        if self._state_cache is None:
            self._state_cache = self.backend.state()
        return self._state_cache

    def _read_state(self) -> BackendState:
        return self._state

    # --- public: what command handlers use ------------------------------------------------
    def statustext(self, severity: int, text: str) -> None:
        """Tell every link (ground stations show these to the operator)."""
        self.broadcast(telemetry.statustext(severity, text))

    def snapshot(self) -> telemetry.Snapshot:
        b = self._breach
        fence = telemetry.FenceView(
            enabled=self.params["FENCE_ENABLE"] == 1,
            breached=b is not None,
            breach_count=self.counters["fence_breaches"],
            breach_type=b.type if b is not None else M.FENCE_BREACH_NONE,
            breach_time_ms=self._breach_time_ms,
        )
        return telemetry.Snapshot(
            self._state, self._sim_s, self._armed, self.home, self.system_id, self._boot_unix_s, fence
        )

    def encode(self, msgid: int):
        """Telemetry message ``msgid`` now; ``KeyError`` if the vehicle has none."""
        return telemetry.encode(msgid, self.snapshot())

    def set_armed(self, armed: bool) -> None:
        if armed == self._armed:
            return
        self._armed = armed
        self.statustext(M.MAV_SEVERITY_INFO, "Throttle armed" if armed else "Throttle disarmed")
        if armed and self.clock.paused:
            self._release_hold()

    def enter_mode(self, mode: int) -> None:
        s = self._state
        if mode == modes.RTL:
            radius = self.params["RTL_RADIUS"] or None
            self._nav.loiter_home(s, self._sim_s, radius)
            self._rtl_altitude()
        elif mode == modes.AUTO:  # AUTO with no mission: circle home
            self._nav.loiter_home(s, self._sim_s)
        elif mode in (modes.LOITER, modes.GUIDED):
            self._nav.loiter_here(s, self._sim_s)
        else:
            self._nav.next_s = self._sim_s
        if mode == modes.GUIDED and self._mode != modes.GUIDED:
            self._setpoint_active = False
        if mode != modes.GUIDED:
            self._owner.release()  # a new GUIDED session starts with nobody owning steering
            self._ladder.steered()
        changed = mode != self._mode
        self._mode = mode
        if changed:
            now_wall = time.monotonic()
            for link in self._links:
                if link.channel.has_peers():
                    link.channel.send_many(self._heartbeat(link, now_wall))

    def set_stream_interval(self, link: Link, msgid: int, interval_s: float) -> None:
        link.streams.set_interval(msgid, interval_s, self._sim_s)

    def relative_altitude_ok(self, up_m: float) -> bool:
        """A commanded altitude (m above home) is sane: finite, above the ground and below
        10 km, and inside the fence's altitudes while those are enforced."""
        if not (math.isfinite(up_m) and 0.0 < up_m <= 10_000.0):
            return False
        p = self.params
        if p["FENCE_ENABLE"] == 1:
            kinds = int(p["FENCE_TYPE"])
            if kinds & 1 and up_m >= p["FENCE_ALT_MAX"] or kinds & 8 and up_m <= p["FENCE_ALT_MIN"]:
                return False
        return True

    def _rtl_altitude(self, breach_type: int | None = None) -> None:
        """RTL's altitude: RTL_ALTITUDE above home, or (-1) the present one, moved inside the fence
        when an altitude limit is what sent it home."""
        p = self.params
        if p["RTL_ALTITUDE"] >= 0:
            self.backend.command_altitude(self.home[2] + p["RTL_ALTITUDE"])
        elif breach_type == M.FENCE_BREACH_MAXALT:
            self.backend.command_altitude(self.home[2] + p["FENCE_ALT_MAX"] - FENCE_ALT_MARGIN_M)
        elif breach_type == M.FENCE_BREACH_MINALT:
            self.backend.command_altitude(self.home[2] + p["FENCE_ALT_MIN"] + FENCE_ALT_MARGIN_M)

    # --- sending --------------------------------------------------------------------------
    def _send_due(self) -> None:
        """What is due on each link now, written together (``Channel.send_many``)."""
        now_wall = time.monotonic()
        held = self.clock.paused
        snap = None
        for link in self._links:
            if not link.channel.has_peers():
                continue
            due = []
            if link.streams.heartbeat_due(self._sim_s, now_wall):
                due += self._heartbeat(link, now_wall)
            for msgid in link.streams.take_due(self._sim_s, now_wall, held):
                snap = snap or self.snapshot()
                due.append(telemetry.encode(msgid, snap))
            link.channel.send_many(due)

    def _heartbeat(self, link: Link, now_wall: float) -> list:
        """The heartbeat due on ``link`` (with FENCE_STATUS while a fence is on, as ArduPilot)."""
        out = [telemetry.heartbeat(self._mode, self._armed, modes.base_mode(self._mode, self._armed))]
        link.streams.heartbeat_sent(self._sim_s, now_wall)
        if self.params["FENCE_ENABLE"] == 1:
            out.append(telemetry.fence_status(self.snapshot()))
        return out

    @property
    def links(self) -> list[Link]:
        return list(self._links)

    def broadcast(self, msg) -> None:
        for link in self._links:
            link.channel.send(msg)

    # --- receiving ------------------------------------------------------------------------
    def _allow_unsigned(self, _codec, msgid: int) -> bool:
        if msgid in UNSIGNED_ALLOWED:
            return True
        self.counters["unsigned_rejected"] += 1
        if msgid == M.MAVLINK_MSG_ID_SET_ATTITUDE_TARGET:
            self.counters["unsigned_setpoints"] += 1
        return False

    def _handle(self, link: Link, msg, peer) -> None:
        if self._peers.is_refused(link.index, peer):
            link.channel.counters.duplicate_system += 1
            return
        if self._peers.refuse_if_duplicate(link.index, peer, msg):
            link.channel.counters.duplicate_system += 1
            self.counters["duplicate_system"] += 1
            self.statustext(
                M.MAV_SEVERITY_CRITICAL, f"Duplicate SYSID {self.system_id} from {peer[0]}:{peer[1]}: ignored"
            )
            return
        if not addressed_to_us(msg, self.system_id):
            link.channel.counters.other_system += 1
            return
        handler = messages.HANDLERS.get(msg.get_type())
        if handler is not None:
            handler(self, link, msg, peer)

    def steer(self, sender: tuple[int, int], demand: tuple[str, float] | None) -> None:
        """A setpoint from ``sender``: ``("bank", rad)``, ``("yaw_rate", rad/s)`` or None (invalid).
        Only in GUIDED, only from the steering owner; applied setpoints feed the failsafe ladder."""
        if self._mode != modes.GUIDED:
            # ArduPlane ignores external attitude outside GUIDED (no ACK exists for it).
            self.counters["setpoints_outside_guided"] += 1
            if self._sim_s - self._warned_outside_guided_s > 5.0:
                self._warned_outside_guided_s = self._sim_s
                self.statustext(M.MAV_SEVERITY_WARNING, f"Attitude target ignored: mode {self.mode_name}, not GUIDED")
            return
        if not self._owner.claim(sender, self._sim_s):
            self.counters["setpoints_not_owner"] += 1
            if self._owner.first_refusal(sender):
                o = self._owner.owner
                self.statustext(
                    M.MAV_SEVERITY_WARNING, f"Steering owned by {o[0]}:{o[1]}; {sender[0]}:{sender[1]} ignored"
                )
            return
        if demand is None:
            self.counters["setpoints_invalid"] += 1
            return
        kind, value = demand
        if kind == "bank":
            self.backend.command_bank(value)
        else:
            self.backend.command_turn_rate(value)
        self.counters["setpoints_applied"] += 1
        self._last_setpoint_s = self._sim_s
        self._ladder.steered()
        self.params.force("STEER_OWNER", float(SteeringOwner.code(sender)))
        if not self._setpoint_active:
            self._setpoint_active = True
            self.statustext(M.MAV_SEVERITY_INFO, "GUIDED: external attitude control")

    # --- modes and timeouts ---------------------------------------------------------------
    def _release_hold(self) -> None:
        """First ARM under ``hold_until_armed``: the flight (and its clock) starts now, at t = 0."""
        self.clock.resume()
        for link in self._links:
            link.streams.release_hold(self._sim_s)
        self.statustext(M.MAV_SEVERITY_INFO, "Armed: simulation clock running")

    def _check_setpoint_timeout(self) -> None:
        if not self._setpoint_active or self._mode != modes.GUIDED:
            return
        if self._sim_s - self._last_setpoint_s > SETPOINT_TIMEOUT_S:
            self._setpoint_active = False
            self._nav.loiter_here(self._state, self._sim_s)
            self._ladder.short(self._sim_s)
            self.counters["setpoint_timeouts"] += 1
            self.statustext(
                M.MAV_SEVERITY_WARNING, f"GUIDED: no attitude target for {SETPOINT_TIMEOUT_S:g} s, loitering"
            )

    def _check_failsafe_long(self) -> None:
        """FS_LONG_TIMEOUT s of the short failsafe's loiter -> FS_LONG_ACTN (ArduPlane's ladder)."""
        if self._mode != modes.GUIDED or not self._ladder.long_due(self._sim_s, self.params["FS_LONG_TIMEOUT"]):
            return
        action = int(self.params["FS_LONG_ACTN"])
        self.counters["failsafe_long"] += 1
        self.statustext(
            M.MAV_SEVERITY_CRITICAL,
            f"Failsafe long: no setpoints {self.params['FS_LONG_TIMEOUT']:g} s more, {FS_LONG_ACTIONS[action]}",
        )
        if action == 1:
            self.enter_mode(modes.RTL)
        elif action == 2:
            self.enter_mode(modes.FBWA)  # glide: wings level, the autopilot holds nothing else

    def _check_fence(self) -> None:
        if self._sim_s < self._next_fence_s:
            return
        self._next_fence_s = self._sim_s + FENCE_PERIOD_S
        if self.params["FENCE_ENABLE"] != 1:
            self._breach = None
            return
        s = self._state
        east, north, up = self._home_frame.to_enu(s.lat_deg, s.lon_deg, s.alt_m)
        breach = fence_breach(east, north, up, self.params)
        was = self._breach
        self._breach = breach
        if breach is None:
            if was is not None:
                self.statustext(M.MAV_SEVERITY_INFO, "Fence breach cleared")
                self.broadcast(telemetry.fence_status(self.snapshot()))
            return
        if was is not None and was.type == breach.type:
            return
        self.counters["fence_breaches"] += 1
        self._breach_time_ms = int(self._sim_s * 1000)
        action = int(self.params["FENCE_ACTION"])
        self.statustext(M.MAV_SEVERITY_CRITICAL, f"{breach.text}, {FENCE_ACTIONS[action]}")
        self.broadcast(telemetry.fence_status(self.snapshot()))
        if action == 1:
            if self._mode != modes.RTL:
                self.enter_mode(modes.RTL)
            self._rtl_altitude(breach.type)

    def _check_owner(self) -> None:
        """Keep STEER_OWNER true: an owner silent for the timeout no longer owns."""
        code = float(SteeringOwner.code(self._owner.current(self._sim_s)))
        if self.params["STEER_OWNER"] != code:
            self.params.force("STEER_OWNER", code)


def serve_many(endpoints: list[VehicleEndpoint], stop: threading.Event, max_wait_s: float = MAX_SELECT_S) -> None:
    """Serve several endpoints from one thread (one core); closes them on the way out.

    Their clocks start together on one wall-clock grid of their physics step
    (``ScaledClock.set_grid``), so the thread wakes once per step for all of them: ten vehicles
    on ten phases of a 50 Hz step woke it ~500 times a second, each time for one."""
    anchor = time.monotonic()
    for endpoint in endpoints:
        endpoint.clock.restart()
        endpoint.clock.set_grid(anchor, endpoint.dt_s)
    loop = _ServeLoop(endpoints, max_wait_s)
    try:
        while not stop.is_set():
            loop.once()
    finally:
        for endpoint in endpoints:
            endpoint.close()


def _sleep_until_input(sockets: list, timeout_s: float) -> list:
    """The loop's one blocking wait: until one of ``sockets`` is readable or the timeout."""
    try:
        ready, _, _ = select.select(sockets, [], [], timeout_s)
    except (OSError, ValueError):  # a socket closed under us: the next pass reads them afresh
        time.sleep(min(timeout_s, 0.01))
        return []
    return ready


def _readable_now(sockets: list) -> list:
    try:
        return select.select(sockets, [], [], 0.0)[0]
    except (OSError, ValueError):
        return []


class _ServeLoop:
    """One pass (:meth:`once`) serves the endpoints that are due: reads what waits on their
    sockets, then advances them (physics, timeouts, telemetry); then sleeps until the next one is
    due, waking early only for input to an endpoint that reads on arrival (a held vehicle)."""

    def __init__(self, endpoints: list[VehicleEndpoint], max_wait_s: float = MAX_SELECT_S):
        self.endpoints = list(endpoints)
        self.max_wait_s = max_wait_s
        self._due_wall = dict.fromkeys(self.endpoints, -math.inf)

    def once(self) -> None:
        try:
            self._once()
        except Exception as exc:  # noqa: BLE001  (no exception leaves the loop, SPEC §11)
            self.endpoints[0]._unexpected(exc, "serving")
            time.sleep(0.001)  # what failed may fail again: never spin on it

    def _once(self) -> None:
        now = time.monotonic()
        due = [e for e in self.endpoints if self._due_wall[e] <= now]
        if due:
            # Sockets are read afresh every pass (tcp clients come and go in serve and send), so
            # select never sees a closed one.
            sockets = [sock for e in due for sock in e.sockets()]
            ready = _readable_now(sockets) if sockets else []
            for endpoint in due:
                if ready:
                    try:
                        endpoint.serve(ready)
                    except Exception as exc:  # noqa: BLE001  (no exception leaves the loop, SPEC §11)
                        endpoint._unexpected(exc, "serving")
                endpoint.advance()
                self._due_wall[endpoint] = time.monotonic() + endpoint.wall_wait_s(self.max_wait_s)
        listening = {sock: e for e in self.endpoints if e.reads_on_arrival for sock in e.sockets()}
        wait = max(0.0, min(self._due_wall.values()) - time.monotonic())
        for sock in _sleep_until_input(list(listening), wait):
            self._due_wall[listening[sock]] = -math.inf  # served (and what it was told acted on) next pass
