"""``VehicleLink`` over MAVLink (pymavlink codec, our sockets), for ArduPlane-like vehicles.

A receive thread keeps the latest telemetry, COMMAND_ACKs, parameters and STATUSTEXTs and
sends our own 1 Hz HEARTBEAT (a vehicle on ``udpin`` learns our address from it). Inside
``with link.inline():`` (the agent's control loop) there is no receive thread: every wait of the
link reads the sockets itself on the caller's thread, and sends the heartbeat when due, so one
telemetry datagram wakes one thread instead of two (on a busy 2-core machine the wake-ups, not
the decoding, are the link's cost). Commands
follow the MAVLink command protocol: resend with ``confirmation + 1`` until an ACK or the
timeout. Link loss is judged on the wall clock (no HEARTBEAT for 3 s), everything else uses
the vehicle's own time stamps.

The link pins its vehicle (SPEC §11): it listens only to the vehicle's system id and autopilot
component, and only from one address: the one we send to (``udpout``), else the first address
those came from. Frames from anywhere else that claim
to be the vehicle are ignored and counted (``counters["foreign_source"]``, ``ignored_sources``):
while ``connect`` runs they make it refuse (two autopilots with one id), after that they cannot
move the agent's state, acknowledge its commands or answer its parameter reads.
"""

import collections
import contextlib
import math
import select
import socket
import threading
import time

from mission.errors import CommandRejected, DuplicateSystemId, LinkLost, LinkTimeout, MissionError, WrongVehicle
from mission.link.base import VehicleInfo, VehicleState
from mission.link.frames import EnuFrame
from vehicles.limits import bank_from_turn_rate, wrap
from vehicles.mavlink_fastpath import FastPath
from vehicles.mavlink_io import Channel, new_codec, parse_url
from vehicles.mavlink_profile import (
    AUTOPILOT_COMPONENT,
    BANK_SETPOINT_MASK,
    COMPANION_COMPONENT,
    FAST_PATH_MESSAGES,
    FORCE_DISARM_MAGIC,
    FULL_ATTITUDE_MASK,
    HEARTBEAT_TIMEOUT_S,
    MAV_CMD_GUIDED_CHANGE_ALTITUDE,
    MAV_CMD_GUIDED_CHANGE_SPEED,
    MODE_NAMES,
    MODES,
    RESULT_NAMES,
    TURN_RATE_SETPOINT_MASK,
    mavlink,
)

M = mavlink
RESEND_S = 1.0  # command protocol: resend an unanswered command after this long
PARAM_RESEND_S = 0.3  # parameter protocol: ask again for a PARAM_VALUE after this long
DUPLICATE_WINDOW_S = 3.0
# Streams only kept as the latest sample (read when the next GLOBAL_POSITION_INT makes a state):
# no waiter wakes for them once connected, unless request_message() asked for one.
QUIET_STREAMS = frozenset({"ATTITUDE", "VFR_HUD", "SYS_STATUS", "SYSTEM_TIME", "GPS_RAW_INT"})
HEARTBEAT_PERIOD_S = 1.0  # our own HEARTBEAT (the vehicle's link-loss check counts on it)
POLL_S = 0.1  # longest select: sockets() is asked again this often (a serial device comes back)
STOP_RECEIVER_S = 2.0  # inline(): how long the receive thread may take to finish its select


class MavlinkVehicleLink:
    """The agent's end of one aircraft's MAVLink link.

    ``url`` in pymavlink form (``udpout:127.0.0.1:14550`` to a vehicle on ``udpin``, or
    ``udpin:0.0.0.0:14550`` for a vehicle that streams to us). ``origin`` is the scenario's
    geodetic origin (``Origin`` or ``EnuFrame``): telemetry is delivered in ENU about it.
    """

    def __init__(
        self,
        url: str,
        system_id: int,
        origin,
        *,
        source_system: int | None = None,
        source_component: int = COMPANION_COMPONENT,
        signing_key: bytes | None = None,
        heartbeat_timeout_s: float = HEARTBEAT_TIMEOUT_S,
        full_attitude: bool = False,
    ):
        self.url = parse_url(url)
        self.system_id = int(system_id)
        self.frame = origin if isinstance(origin, EnuFrame) else EnuFrame.from_origin(origin)
        self._source = (source_system if source_system is not None else self.system_id, source_component)
        self._key = signing_key
        self.heartbeat_timeout_s = heartbeat_timeout_s
        self._bank_mask = FULL_ATTITUDE_MASK if full_attitude else BANK_SETPOINT_MASK
        self._channel: Channel | None = None
        self._send_lock = threading.Lock()
        self._cond = threading.Condition()
        self._thread: threading.Thread | None = None
        self._thread_stop: threading.Event | None = None  # set to end the current receive thread
        self._wake_r, self._wake_w = socket.socketpair()  # wakes the receive thread's select to stop it
        self._wake_r.setblocking(False)
        self._inline_owner: int | None = None  # thread ident reading the sockets itself (inline())
        self._next_heartbeat = 0.0  # monotonic; shared by the thread and inline reads (one cadence)
        self._closed = threading.Event()
        self._t0 = time.monotonic()
        # Everything below is written under self._cond by whoever reads the link (the receive thread,
        # or the inline() owner).
        self._heartbeat = None
        self._heartbeat_wall = -math.inf
        self._heartbeats = 0
        self._telemetry_count = 0
        self._autopilot_sources: dict[tuple, float] = {}  # while connecting: who claims to be the vehicle
        self._pinned: tuple | None = None  # the vehicle's address: the first source of its frames
        self._connected = False  # after connect(): other sources are ignored, no longer fatal
        self.ignored_sources: dict[tuple, int] = {}  # address -> frames ignored (claimed to be the vehicle)
        self._other_systems: set[int] = set()
        self._attitude = None
        self._vfr = None
        self._state: VehicleState | None = None
        self._acks: dict[int, object] = {}
        self._params: dict[str, float] = {}
        self._param_count: int | None = None
        self._messages: dict[str, object] = {}
        self._requested: dict[str, int] = {}  # message name -> request_message() calls waiting for it
        self.statustexts: collections.deque = collections.deque(maxlen=100)
        self.statustext_count = 0  # ever received (the deque keeps the last 100)
        self.setpoints_sent = 0

    # --- connection -----------------------------------------------------------------------
    def open(self, timeout_s: float = 10.0) -> "MavlinkVehicleLink":
        """Open the socket and start receiving (``connect`` does this if needed)."""
        if self._channel is None:
            codec = new_codec(*self._source, key=self._key)
            self._channel = Channel(self.url, codec, connect_timeout_s=timeout_s)
            self._channel.fast_path = FastPath(FAST_PATH_MESSAGES)
            if self.url.kind == "udpout":
                # We know where the vehicle is: the address we send to. Pin it before anything
                # arrives, so a spoofer that speaks first cannot become "the vehicle".
                self._pinned = (socket.gethostbyname(self.url.host), self.url.port)
            self._start_receiver()
        return self

    @contextlib.contextmanager
    def inline(self):
        """Read the link on this thread while the block runs: the receive thread is stopped and
        every wait (``wait_state``, commands, parameters, STATUSTEXTs, heartbeats) reads the
        sockets itself and sends our HEARTBEAT when due; ``state()`` takes in what has already
        arrived. Other threads may still read the state and counters, and their waits are woken
        by this thread's reads. On exit the receive thread runs again."""
        if self._channel is None:
            raise MissionError(f"link to system {self.system_id} is not open")
        if self._inline_owner is not None:
            raise MissionError(f"link to system {self.system_id} is already read inline")
        self._stop_receiver()
        self._inline_owner = threading.get_ident()
        try:
            yield self
        finally:
            self._inline_owner = None
            if not self._closed.is_set():
                self._start_receiver()

    @property
    def receiving_thread(self) -> threading.Thread | None:
        """The receive thread, None while the link is read inline (or not open)."""
        return self._thread

    @property
    def local_address(self) -> tuple[str, int]:
        """Our socket's address (for a ``udpin`` link opened on port 0)."""
        if self._channel is None:
            raise MissionError("link is not open")
        return self._channel.local_address

    def connect(self, timeout_s: float = 10.0) -> VehicleInfo:
        """Open the link and wait for the vehicle's heartbeat; check id, type and uniqueness."""
        self.open(timeout_s)
        deadline = time.monotonic() + timeout_s
        # The duplicate check listens for one heartbeat period: between our vehicle's first two
        # heartbeats (1 Hz) every other autopilot with its id has sent one too. Telemetry alone
        # is not enough (it comes at 10-50 Hz; a second vehicle may send only heartbeats until
        # it hears us). A timeout with one heartbeat is accepted: check() keeps watching for a
        # duplicate for as long as the link runs.
        self._wait_for(
            lambda: self._heartbeat is not None and (self._heartbeats >= 2 or len(self._autopilot_sources) > 1),
            max(0.0, deadline - time.monotonic()),
        )
        with self._cond:
            heartbeat = self._heartbeat
            others = sorted(self._other_systems)
        if heartbeat is None:
            heard = f" (heard systems {others})" if others else " (heard nothing)"
            bad = self._channel.counters.bad_signature
            if bad:
                heard = f" ({bad} frames failed the signature check: is the signing key right?)"
            hint = self._channel.diagnosis()  # serial: unplugged, or bytes but no frames (baud)
            if hint:
                heard = f" ({hint})"
            raise LinkTimeout(f"no heartbeat from system {self.system_id} on {self.url} within {timeout_s:g} s{heard}")
        if heartbeat.type != M.MAV_TYPE_FIXED_WING:
            raise WrongVehicle(
                f"system {self.system_id} on {self.url} is MAV_TYPE {heartbeat.type}, not a fixed-wing (1)"
            )
        if heartbeat.autopilot == M.MAV_AUTOPILOT_INVALID:
            raise WrongVehicle(f"system {self.system_id} on {self.url} is not an autopilot")
        self.check()
        with self._cond:
            self._connected = True
            address = ":".join(str(p) for p in (self._pinned or ("?", "?")))
        return VehicleInfo(self.system_id, heartbeat.type, heartbeat.autopilot, address)

    def close(self) -> None:
        self._closed.set()
        thread = self._thread
        if thread is not None and thread is not threading.current_thread():
            try:
                self._wake_w.send(b"\0")
            except OSError:
                pass
            thread.join(1.0)
        if self._channel is not None:
            self._channel.close()
        for sock in (self._wake_r, self._wake_w):
            sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @property
    def link_lost(self) -> bool:
        return self._heartbeat is not None and time.monotonic() - self._heartbeat_wall > self.heartbeat_timeout_s

    @property
    def heartbeat_count(self) -> int:
        return self._heartbeats

    @property
    def pinned_address(self) -> tuple | None:
        """The address the vehicle's frames are accepted from (None before the first one)."""
        return self._pinned

    def check(self) -> None:
        """Raise ``LinkLost``, or while connecting ``DuplicateSystemId``, if the link is not trustworthy."""
        with self._cond:
            now = time.monotonic()
            sources = [s for s, t in self._autopilot_sources.items() if now - t < DUPLICATE_WINDOW_S]
            connected = self._connected
        if len(sources) > 1 and not connected:
            where = ", ".join(f"{h}:{p}" for h, p in sorted(sources))
            raise DuplicateSystemId(
                f"two autopilots answer as system {self.system_id} on {self.url} (from {where}); refusing both"
            )
        # A serial device unplugged (or just back) is waited for, not given up: the vehicle flies its
        # own failsafe meanwhile and the agent steers again when the heartbeats return.
        if self.link_lost and not self._channel.recovering:
            raise LinkLost(
                f"system {self.system_id}: no heartbeat for {time.monotonic() - self._heartbeat_wall:.1f} s on {self.url}"
            )

    # --- commands -------------------------------------------------------------------------
    def set_mode(self, mode: str, timeout_s: float = 3.0) -> None:
        """Switch to an ArduPlane mode by name ("GUIDED") and confirm by ACK."""
        if isinstance(mode, str):
            if mode.upper() not in MODES:
                raise MissionError(f"unknown ArduPlane mode {mode!r} (known: {', '.join(MODES)})")
            number = MODES[mode.upper()]
        else:
            number = int(mode)
        self.command_long(
            M.MAV_CMD_DO_SET_MODE, (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, number), f"set_mode({mode})", timeout_s
        )

    def arm(self, timeout_s: float = 3.0) -> None:
        self.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, (1,), "arm()", timeout_s)

    def disarm(self, force: bool = False, timeout_s: float = 3.0) -> None:
        self.command_long(
            M.MAV_CMD_COMPONENT_ARM_DISARM, (0, FORCE_DISARM_MAGIC if force else 0), "disarm()", timeout_s
        )

    def set_airspeed(self, speed_mps: float, timeout_s: float = 3.0) -> None:
        """MAV_CMD_GUIDED_CHANGE_SPEED (43000), airspeed, maximum acceleration. GUIDED only."""
        self.command_long(
            MAV_CMD_GUIDED_CHANGE_SPEED,
            (M.SPEED_TYPE_AIRSPEED, speed_mps, 0),
            f"set_airspeed({speed_mps:g})",
            timeout_s,
        )

    def set_altitude(self, altitude_m: float, timeout_s: float = 3.0) -> None:
        """MAV_CMD_GUIDED_CHANGE_ALTITUDE (43001) as COMMAND_INT, relative to home. GUIDED only."""
        self.command_int(
            MAV_CMD_GUIDED_CHANGE_ALTITUDE,
            M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
            z=float(altitude_m),
            name=f"set_altitude({altitude_m:g})",
            timeout_s=timeout_s,
        )

    def prepare_guided(
        self,
        speed_mps: float,
        altitude_m: float,
        timeout_s: float = 3.0,
        *,
        stream_rates_hz: dict[int, float] | None = None,
        before_arm=None,
    ):
        """The agent's start sequence, each step confirmed: GUIDED, the telemetry streams
        ``stream_rates_hz`` (message id -> Hz, if given), airspeed and altitude, ``before_arm()``
        (if given), arm. A refused rate fails the sequence only for the control loop's own inputs
        (GLOBAL_POSITION_INT, ATTITUDE); for any other stream it only costs bytes.

        Everything but arming comes first, so callers that gather at ``before_arm`` (``mission
        start --wait-for-swarm``) arm within one command round trip of each other. An autopilot
        that takes airspeed/altitude only when armed gets them again after arming. Returns what
        ``before_arm`` returned (None without it).
        """
        self.set_mode("GUIDED", timeout_s)
        for msgid, hz in (stream_rates_hz or {}).items():
            try:
                self.set_message_interval(msgid, hz, timeout_s)
            except CommandRejected:
                if msgid in (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, M.MAVLINK_MSG_ID_ATTITUDE):
                    raise
        try:
            self.set_airspeed(speed_mps, timeout_s)
            self.set_altitude(altitude_m, timeout_s)
            speed_set = True
        except CommandRejected:
            speed_set = False
        gathered = before_arm() if before_arm is not None else None
        self.arm(timeout_s)
        if not speed_set:
            self.set_airspeed(speed_mps, timeout_s)
            self.set_altitude(altitude_m, timeout_s)
        return gathered

    def set_message_interval(self, msgid: int, rate_hz: float, timeout_s: float = 3.0) -> None:
        interval_us = -1 if rate_hz <= 0 else int(1e6 / rate_hz)
        self.command_long(
            M.MAV_CMD_SET_MESSAGE_INTERVAL, (msgid, interval_us), f"set_message_interval({msgid})", timeout_s
        )

    def request_message(self, msgid: int, timeout_s: float = 3.0):
        """REQUEST_MESSAGE and return the message that follows the ACK."""
        name = M.mavlink_map[msgid].msgname if msgid in M.mavlink_map else str(msgid)
        with self._cond:
            self._messages.pop(name, None)
            self._requested[name] = self._requested.get(name, 0) + 1
        try:
            self.command_long(M.MAV_CMD_REQUEST_MESSAGE, (msgid,), f"request_message({name})", timeout_s)
            found = self._wait_for(lambda: name in self._messages and (self._messages[name],), timeout_s)
            if not found:
                raise LinkTimeout(f"system {self.system_id} acked request_message({name}) but sent none")
            return found[0]
        finally:
            with self._cond:
                self._requested[name] -= 1
                if not self._requested[name]:
                    del self._requested[name]

    def command_long(self, command: int, params=(), name: str | None = None, timeout_s: float = 3.0) -> int:
        p = [float(v) for v in params] + [0.0] * (7 - len(params))

        def build(confirmation):
            return M.MAVLink_command_long_message(self.system_id, AUTOPILOT_COMPONENT, command, confirmation, *p)

        return self._command(command, build, name or f"command {command}", timeout_s)

    def command_int(
        self,
        command: int,
        frame: int,
        params=(),
        x: int = 0,
        y: int = 0,
        z: float = 0.0,
        name: str | None = None,
        timeout_s: float = 3.0,
    ) -> int:
        p = [float(v) for v in params] + [0.0] * (4 - len(params))

        def build(_confirmation):
            return M.MAVLink_command_int_message(self.system_id, AUTOPILOT_COMPONENT, frame, command, 0, 0, *p, x, y, z)

        return self._command(command, build, name or f"command {command}", timeout_s)

    def _command(self, command: int, build, name: str, timeout_s: float) -> int:
        if self._channel is None:
            raise MissionError(f"{name}: link to system {self.system_id} is not connected")
        deadline = time.monotonic() + timeout_s
        with self._cond:
            self._acks.pop(command, None)
        confirmation = 0
        while True:
            self._send(build(confirmation))
            resend_at = min(deadline, time.monotonic() + RESEND_S)
            self._wait_for(lambda: command in self._acks, max(0.0, resend_at - time.monotonic()))
            with self._cond:
                ack = self._acks.pop(command, None)
            while ack is not None and ack.result == M.MAV_RESULT_IN_PROGRESS:
                self._wait_for(lambda: command in self._acks, max(0.0, deadline - time.monotonic()))
                with self._cond:
                    ack = self._acks.pop(command, None)
            if ack is not None:
                if ack.result == M.MAV_RESULT_ACCEPTED:
                    return ack.result
                raise CommandRejected(name, ack.result, RESULT_NAMES.get(ack.result, "unknown result"))
            self.check()
            if time.monotonic() >= deadline:
                raise LinkTimeout(f"{name}: no COMMAND_ACK from system {self.system_id} within {timeout_s:g} s")
            confirmation = min(confirmation + 1, 255)

    # --- parameters -----------------------------------------------------------------------
    def get_param(self, name: str, timeout_s: float = 3.0) -> float:
        """PARAM_REQUEST_READ, asked again every ``PARAM_RESEND_S`` until a PARAM_VALUE or the
        timeout (as ground stations do: one lost frame must not read as "no such parameter")."""
        with self._cond:
            self._params.pop(name, None)
        deadline = time.monotonic() + timeout_s
        while True:
            self._send(M.MAVLink_param_request_read_message(self.system_id, AUTOPILOT_COMPONENT, name.encode(), -1))
            wait = min(PARAM_RESEND_S, deadline - time.monotonic())
            found = self._wait_for(lambda: name in self._params and (self._params[name],), max(0.0, wait))
            if found:
                return found[0]
            if time.monotonic() >= deadline:
                raise LinkTimeout(f"system {self.system_id}: no PARAM_VALUE for {name} within {timeout_s:g} s")

    def set_param(self, name: str, value: float, timeout_s: float = 3.0) -> float:
        """PARAM_SET; returns the value the vehicle reports back (it may refuse and keep the old)."""
        with self._cond:
            self._params.pop(name, None)
        self._send(
            M.MAVLink_param_set_message(
                self.system_id, AUTOPILOT_COMPONENT, name.encode(), float(value), M.MAV_PARAM_TYPE_REAL32
            )
        )
        return self._wait_param(name, None, timeout_s)

    def list_params(self, timeout_s: float = 5.0) -> dict[str, float]:
        with self._cond:
            self._params.clear()
            self._param_count = None
        self._send(M.MAVLink_param_request_list_message(self.system_id, AUTOPILOT_COMPONENT))
        found = self._wait_for(
            lambda: self._param_count is not None and len(self._params) >= self._param_count and (dict(self._params),),
            timeout_s,
        )
        if not found:
            raise LinkTimeout(f"system {self.system_id}: parameter list incomplete after {timeout_s:g} s")
        return found[0]

    def bank_limits_deg(self, timeout_s: float = 1.0) -> tuple[tuple[float, float], str] | None:
        """The vehicle's own bank limits ``((left, right) degrees, parameter names)``, or None.

        Ours (and a damaged airframe's) are per side, the extension ``CN_ROLL_LFT_DEG``/``CN_ROLL_RGT_DEG``;
        ArduPlane has one symmetric limit, ``ROLL_LIMIT_DEG`` (4.5+) or ``LIM_ROLL_CD``
        (centidegrees, before). An autopilot silently ignores reads of parameters it lacks, so
        each try waits ``timeout_s``.
        """
        for names, scale in ((("CN_ROLL_LFT_DEG", "CN_ROLL_RGT_DEG"), 1.0), (("ROLL_LIMIT_DEG",), 1.0),
                             (("LIM_ROLL_CD",), 0.01)):  # fmt: skip
            try:
                values = [self.get_param(n, timeout_s) * scale for n in names]
            except LinkTimeout:
                continue
            if all(math.isfinite(v) and 0.0 < v < 90.0 for v in values):
                left, right = values if len(values) == 2 else values * 2
                return (float(left), float(right)), "/".join(names)
        return None

    def steering_owner(self, timeout_s: float = 1.0) -> int | None:
        """Who steers the vehicle now, from its read-only ``CN_STEER_OWNER`` parameter (ours): ``sysid*256 +
        compid`` of the controller whose setpoints it follows, 0 for nobody (an owner silent for
        the 3 s setpoint timeout no longer owns). None when the vehicle has no such parameter
        (ArduPlane does not): then ownership cannot be checked from here."""
        try:
            code = self.get_param("CN_STEER_OWNER", timeout_s)
        except LinkTimeout:
            return None
        return int(code) if math.isfinite(code) and code >= 0 else None

    def _wait_param(self, name, _unused, timeout_s) -> float:
        found = self._wait_for(lambda: name in self._params and (self._params[name],), timeout_s)
        if not found:
            raise LinkTimeout(f"system {self.system_id}: no PARAM_VALUE for {name} within {timeout_s:g} s")
        return found[0]

    # --- setpoints ------------------------------------------------------------------------
    def send_bank(self, bank_rad: float) -> None:
        """SET_ATTITUDE_TARGET carrying ``bank_rad`` (+ right) as the roll of q."""
        half = 0.5 * float(bank_rad)
        q = [math.cos(half), math.sin(half), 0.0, 0.0]
        self._send(
            M.MAVLink_set_attitude_target_message(
                self._ms(), self.system_id, AUTOPILOT_COMPONENT, self._bank_mask, q, 0.0, 0.0, 0.0, 0.0
            )
        )
        self.setpoints_sent += 1

    def send_turn_rate(self, u_radps: float, speed_mps: float | None = None) -> None:
        """Turn-rate command (+ left) sent as the coordinated bank ``phi = -atan(u*V/g)``."""
        if speed_mps is None:
            state = self._state
            if state is None:
                raise MissionError(f"system {self.system_id}: no telemetry yet, give speed_mps")
            speed_mps = state.airspeed_mps
        self.send_bank(float(bank_from_turn_rate(u_radps, speed_mps)))

    def send_yaw_rate(self, u_radps: float) -> None:
        """Body-rate form: attitude ignored, yaw rate = turn rate (sent + clockwise, MAVLink sign)."""
        self._send(
            M.MAVLink_set_attitude_target_message(
                self._ms(),
                self.system_id,
                AUTOPILOT_COMPONENT,
                TURN_RATE_SETPOINT_MASK,
                [1.0, 0, 0, 0],
                0.0,
                0.0,
                -float(u_radps),
                0.0,
            )
        )
        self.setpoints_sent += 1

    # --- telemetry ------------------------------------------------------------------------
    def state(self) -> VehicleState | None:
        if self._inline_owner == threading.get_ident():
            # What has arrived meanwhile, as the receive thread would have taken it in (the agent
            # judges a tick late by it), and our HEARTBEAT if due (a caller may poll, not wait).
            self._heartbeat_if_due(time.monotonic())
            self._read(0.0)
        return self._state

    def wait_state(self, newer_than_s: float | None = None, timeout_s: float = 1.0) -> VehicleState:
        """Block until a state stamped later than ``newer_than_s`` (vehicle time) arrives."""
        ok = self._wait_for(
            lambda: (
                self._state is not None
                and (newer_than_s is None or self._state.time_s > newer_than_s)
                or self._closed.is_set()
            ),
            timeout_s,
        )
        state = self._state
        if not ok or state is None:
            self.check()
            raise LinkTimeout(f"system {self.system_id}: no telemetry newer than {newer_than_s} within {timeout_s:g} s")
        return state

    def wait_statustext(self, contains: str, timeout_s: float = 5.0) -> str:
        """Wait for a STATUSTEXT containing ``contains`` (seen since the link opened)."""
        found = self._wait_for(lambda: next(((t,) for t in self.statustexts if contains in t), None), timeout_s)
        if not found:
            raise LinkTimeout(f"system {self.system_id}: no STATUSTEXT with {contains!r} within {timeout_s:g} s")
        return found[0]

    def statustexts_since(self, count: int) -> tuple[list[str], int]:
        """STATUSTEXTs received after the first ``count`` (at most the last 100), and the new count."""
        with self._cond:
            total = self.statustext_count
            new = min(total - count, len(self.statustexts))
            return (list(self.statustexts)[-new:] if new > 0 else []), total

    def wait_heartbeat(self, predicate=lambda hb: True, timeout_s: float = 3.0):
        """Wait for a heartbeat (newer than now) satisfying ``predicate``."""
        with self._cond:
            start = self._heartbeats
        found = self._wait_for(
            lambda: self._heartbeats > start and predicate(self._heartbeat) and (self._heartbeat,), timeout_s
        )
        if not found:
            raise LinkTimeout(f"system {self.system_id}: no matching heartbeat within {timeout_s:g} s")
        return found[0]

    @property
    def counters(self) -> dict:
        return self._channel.counters.as_dict() if self._channel else {}

    # --- internals ------------------------------------------------------------------------
    def _ms(self) -> int:
        return int((time.monotonic() - self._t0) * 1000) & 0xFFFFFFFF

    def _send(self, msg) -> None:
        if self._channel is None:
            raise MissionError(f"link to system {self.system_id} is not connected")
        with self._send_lock:
            self._channel.send(msg)  # signed frames stamped on real time (vehicles.signing.keep_on_time)

    def _send_heartbeat(self) -> None:
        self._send(
            M.MAVLink_heartbeat_message(
                M.MAV_TYPE_ONBOARD_CONTROLLER, M.MAV_AUTOPILOT_INVALID, 0, 0, M.MAV_STATE_ACTIVE, 3
            )
        )

    def _heartbeat_if_due(self, now: float) -> float:
        """Send our HEARTBEAT if one is due; the seconds until the next is."""
        if now >= self._next_heartbeat:
            try:
                self._send_heartbeat()
            except OSError:
                pass
            self._next_heartbeat = now + HEARTBEAT_PERIOD_S
        return self._next_heartbeat - now

    def _read(self, wait_s: float, wake=None) -> bool:
        """Wait up to ``wait_s`` for the sockets (or ``wake``), take in what arrived; False if the
        channel is closed."""
        channel = self._channel
        try:
            ready, _, _ = select.select(channel.sockets() + ([wake] if wake is not None else []), [], [], wait_s)
        except (OSError, ValueError):
            return False
        for sock in ready:
            if sock is wake:
                continue
            self._on_received(channel.receive(sock))
        return True

    def _on_received(self, received: list) -> None:
        """Take in the ``(message, peer)`` pairs of one read (one datagram on UDP)."""
        for msg, peer in received:
            self._on_message(msg, peer)

    def _start_receiver(self) -> None:
        self._thread_stop = threading.Event()  # the new thread's own: taken as it starts
        self._thread = threading.Thread(target=self._receive_loop, name=f"link-{self.system_id}", daemon=True)
        self._thread.start()

    def _stop_receiver(self) -> None:
        thread, self._thread = self._thread, None
        if thread is None:
            return
        self._thread_stop.set()
        # Wake its select at once: waiting out a datagram or POLL_S delayed the agent's first tick
        # by up to 0.1 s wall, and the first position it publishes is the one the others' formation
        # snapshot takes (a 0.3 s later start at 3x put an 87 m/s leader 26 m from its t = 0 spot).
        try:
            self._wake_w.send(b"\0")
        except OSError:
            pass
        thread.join(STOP_RECEIVER_S)
        if thread.is_alive():  # two readers of one socket would split its datagrams between them
            self._thread = thread
            raise MissionError(f"link to system {self.system_id}: the receive thread did not stop")

    def _receive_loop(self) -> None:
        stop = self._thread_stop  # _stop_receiver joins this thread before another is started
        while not self._closed.is_set() and not stop.is_set():
            self._heartbeat_if_due(time.monotonic())
            if not self._read(POLL_S, wake=self._wake_r):
                break
        try:
            while self._wake_r.recv(64):  # drain the wake-up (non-blocking)
                pass
        except OSError:
            pass
        with self._cond:
            self._cond.notify_all()

    def _wait_for(self, predicate, timeout_s: float):
        """``predicate()`` (evaluated under the lock) once true, or its last value after ``timeout_s``.

        Inline on this thread, the wait reads the sockets itself: one select per datagram (no
        thread to wake, no condition to signal) and the HEARTBEAT when due. Any other thread
        waits on the condition, woken by whoever takes the messages in."""
        if self._inline_owner != threading.get_ident():
            with self._cond:
                return self._cond.wait_for(predicate, timeout=timeout_s)
        deadline = time.monotonic() + timeout_s
        while True:
            now = time.monotonic()
            until_heartbeat = self._heartbeat_if_due(now)
            with self._cond:
                result = predicate()
            if result or now >= deadline or self._closed.is_set():
                return result
            if not self._read(min(deadline - now, until_heartbeat, POLL_S)):
                self._closed.wait(min(deadline - now, POLL_S))  # closed under us: no busy loop

    def _on_message(self, msg, peer) -> None:
        src = msg.get_srcSystem()
        if src != self.system_id:
            self._other_systems.add(src)
            self._channel.counters.other_system += 1
            return
        if msg.get_srcComponent() != AUTOPILOT_COMPONENT:
            self._channel.counters.count("other_component")
            return
        kind = msg.get_type()
        with self._cond:
            if not self._connected:
                self._autopilot_sources[peer] = time.monotonic()
            if self._pinned is None:
                self._pinned = peer
            elif peer != self._pinned:
                # Someone else claims to be our vehicle (a spoofer, a replay from another port, or a
                # second autopilot with its id): never let it move our state or answer for it.
                self._channel.counters.count("foreign_source")
                self.ignored_sources[peer] = self.ignored_sources.get(peer, 0) + 1
                if not self._connected:
                    self._cond.notify_all()
                return
            if kind == "HEARTBEAT":
                self._heartbeat = msg
                self._heartbeat_wall = time.monotonic()
                self._heartbeats += 1
            elif kind == "GLOBAL_POSITION_INT":
                self._telemetry_count += 1
                self._state = self._make_state(msg)
            elif kind == "ATTITUDE":
                self._telemetry_count += 1
                self._attitude = msg
            elif kind == "VFR_HUD":
                self._vfr = msg
            elif kind == "COMMAND_ACK":
                if msg.target_system in (0, self._source[0]) and msg.target_component in (0, self._source[1]):
                    self._acks[msg.command] = msg
            elif kind == "PARAM_VALUE":
                name = (
                    msg.param_id.split("\0", 1)[0]
                    if isinstance(msg.param_id, str)
                    else msg.param_id.decode().split("\0", 1)[0]
                )
                self._params[name] = float(msg.param_value)
                self._param_count = msg.param_count
            elif kind == "STATUSTEXT":
                text = msg.text if isinstance(msg.text, str) else msg.text.decode("ascii", "replace")
                self.statustexts.append(text.split("\0", 1)[0])
                self.statustext_count += 1
            self._messages[kind] = msg
            # Wake the waiters (the control loop waits on every sample) only for what one of them
            # can be waiting for: a stream that no one waits on, once connected, wakes nobody
            # (ATTITUDE at the control rate would wake the control loop twice a tick for nothing).
            if not self._connected or kind not in QUIET_STREAMS or kind in self._requested:
                self._cond.notify_all()

    def _make_state(self, pos) -> VehicleState:
        lat, lon, alt = pos.lat * 1e-7, pos.lon * 1e-7, pos.alt * 1e-3
        east, north, up = self.frame.to_enu(lat, lon, alt)
        vn, ve, vd = pos.vx * 0.01, pos.vy * 0.01, pos.vz * 0.01
        att = self._attitude
        if att is not None:
            yaw, roll, pitch = att.yaw, att.roll, att.pitch
            cos_pitch = max(math.cos(pitch), 1e-3)
            psi_dot = (att.pitchspeed * math.sin(roll) + att.yawspeed * math.cos(roll)) / cos_pitch
        else:
            yaw, roll, psi_dot = math.radians(pos.hdg * 0.01), 0.0, 0.0
        gamma = float(wrap(math.pi / 2 - yaw))
        hb = self._heartbeat
        mode = MODE_NAMES.get(hb.custom_mode, f"MODE_{hb.custom_mode}") if hb is not None else "UNKNOWN"
        armed = bool(hb is not None and hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
        groundspeed = math.hypot(vn, ve)
        airspeed = self._vfr.airspeed if self._vfr is not None else groundspeed
        return VehicleState(
            time_s=pos.time_boot_ms * 1e-3,
            position_enu_m=(float(east), float(north), float(up)),
            velocity_enu_mps=(ve, vn, -vd),
            lat_deg=lat,
            lon_deg=lon,
            alt_m=alt,
            gamma_rad=gamma,
            course_rad=math.atan2(vn, ve) if groundspeed > 0.01 else gamma,
            bank_rad=roll,
            turn_rate_radps=-psi_dot,
            airspeed_mps=float(airspeed),
            groundspeed_mps=groundspeed,
            mode=mode,
            armed=armed,
            heartbeat_seq=self._heartbeats,
        )
