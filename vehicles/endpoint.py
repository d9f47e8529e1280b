"""The vehicle-side MAVLink endpoint: an ArduPlane-flavoured autopilot around a physics backend.

It owns what an autopilot owns (SPEC §6): modes, arming, commands and their COMMAND_ACK
results as ArduPilot gives them, parameters, telemetry streams per link, the 3 s
external-attitude timeout, signing, refusal of a second autopilot with our system id, and the
simple navigation of its non-GUIDED modes. Physics only through ``PhysicsBackend``.

Clocks: physics, streams, stamps and the setpoint timeout run on the scaled clock of SPEC §9;
heartbeats go out once per simulated second but at least once per wall second, so link-loss
detection (wall clock) never depends on the time scale.

``hold_until_armed``: like a SITL aircraft on the ground, the simulated clock and the physics
stand still (at t = 0, the initial state) until the first ARM; heartbeats, commands, parameters
and the telemetry streams (at their rates in wall seconds, all stamped t = 0) carry on, so a
ground station or an agent sees the aircraft waiting where its scenario puts it.
"""

import math
import select
import threading
import time
from dataclasses import dataclass, field

import pymap3d

from vehicles import loiter
from vehicles.backend import BackendState, PhysicsBackend
from vehicles.clock import ScaledClock
from vehicles.mavlink_io import Channel, new_codec
from vehicles.mavlink_profile import (
    ATT_IGNORE_ATTITUDE,
    ATT_IGNORE_ROLL_RATE,
    ATT_IGNORE_YAW_RATE,
    AUTOPILOT_COMPONENT,
    DATA_STREAMS,
    DEFAULT_STREAM_HZ,
    FORCE_DISARM_MAGIC,
    MAV_CMD_GUIDED_CHANGE_ALTITUDE,
    MAV_CMD_GUIDED_CHANGE_SPEED,
    MODE_NAMES,
    MODES,
    SETPOINT_TIMEOUT_S,
    mavlink,
)
from vehicles.params import param_specs

M = mavlink
NAV_PERIOD_S = 0.1  # loiter guidance rate (simulated seconds)
MAX_LAG_WALL_S = 0.25  # wall time the loop may fall behind before it slips the clock
MAX_SELECT_S = 0.05
FIRMWARE_VERSION = (4 << 24) | (5 << 16) | (0 << 8) | 255  # reported as "4.5.0 official"
SENSORS = (
    M.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | M.MAV_SYS_STATUS_SENSOR_3D_MAG
    | M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | M.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE
    | M.MAV_SYS_STATUS_SENSOR_GPS
    | M.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
    | M.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | M.MAV_SYS_STATUS_SENSOR_YAW_POSITION
    | M.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | M.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    | M.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | M.MAV_SYS_STATUS_AHRS
)
# Sender types that are not autopilots: they may share our system id (companion computers).
NON_VEHICLE_TYPES = {M.MAV_TYPE_GCS, M.MAV_TYPE_ONBOARD_CONTROLLER, M.MAV_TYPE_GENERIC}
ALT_FRAMES_RELATIVE = {
    M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    M.MAV_FRAME_GLOBAL_TERRAIN_ALT,  # flat world: terrain is the home altitude
    M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
}
ALT_FRAMES_ABSOLUTE = {M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT}


@dataclass(frozen=True)
class Command:
    """COMMAND_LONG and COMMAND_INT in one shape (ArduPilot converts LONG to INT the same way)."""

    command: int
    params: tuple[float, float, float, float]
    x: float
    y: float
    z: float
    frame: int
    confirmation: int


@dataclass
class _Link:
    index: int
    channel: Channel
    intervals_s: dict[int, float]  # msgid -> simulated seconds between sends (0: off)
    next_due_s: dict[int, float] = field(default_factory=dict)
    next_heartbeat_s: float = 0.0
    last_heartbeat_wall: float = -math.inf
    held_due_wall: dict[int, float] = field(default_factory=dict)  # msgid -> wall time (while held)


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
    ):
        if not 1 <= system_id <= 250:
            raise ValueError(f"system_id must be in 1..250, got {system_id}")
        if not urls:
            raise ValueError("at least one MAVLink URL is needed")
        self.system_id = system_id
        self.backend = backend
        self.home = tuple(float(v) for v in home)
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
        }
        self._sim_s = 0.0
        self._state: BackendState = backend.state()
        self._mode = MODES[initial_mode]
        self._armed = False
        self._setpoint_active = False
        self._last_setpoint_s = -math.inf
        self._loiter_centre = (self._state.lat_deg, self._state.lon_deg, self._state.alt_m)
        self._next_nav_s = 0.0
        self._refused_peers: set[tuple[int, tuple]] = set()
        self._warned_outside_guided_s = -math.inf
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._boot_unix_s = time.time()
        self._followup = None  # a message a command handler wants sent right after its ACK

        speed = self._state.airspeed_mps
        lo, hi = airspeed_range_mps or (0.5 * speed, 1.5 * speed)
        self._links: list[_Link] = []
        for index, url in enumerate(urls):
            codec = new_codec(
                system_id, AUTOPILOT_COMPONENT, signing_key, link_id=index, allow_unsigned=self._allow_unsigned
            )
            channel = Channel(url, codec)
            self._links.append(_Link(index, channel, {m: 1.0 / hz for m, hz in DEFAULT_STREAM_HZ.items()}))
        self._param_specs = {p.name: p for p in param_specs(len(urls))}
        self._param_order = [p.name for p in param_specs(len(urls))]
        left_deg, right_deg = self._initial_bank_limits_deg()
        self._params: dict[str, float] = {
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
                self._params[f"SR{link.index}_{suffix}"] = float(round(DEFAULT_STREAM_HZ.get(ids[0], 0.0)))
        self._enter_mode(self._mode)

    # --- public ---------------------------------------------------------------------------
    @property
    def addresses(self) -> list[str]:
        """Where each link listens or sends, e.g. ``['udpin:127.0.0.1:40123']``."""
        return [link.channel.describe() for link in self._links]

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

    def stats(self) -> dict:
        """Endpoint counters plus each link's (``link0_bad_crc`` ...)."""
        out = dict(self.counters)
        for link in self._links:
            for key, value in link.channel.counters.as_dict().items():
                out[f"link{link.index}_{key}"] = value
        out["sim_time_s"] = self._sim_s
        return out

    def run(self, stop: threading.Event | None = None) -> None:
        """Serve until ``stop`` (or ``self.stop()``) is set; closes the sockets on the way out."""
        stop = stop or self._stop
        if self._sim_s == 0.0:
            self.clock.restart()
        try:
            while not stop.is_set() and not self._stop.is_set():
                self.poll()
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

    # --- the loop -------------------------------------------------------------------------
    def poll(self, max_wait_s: float = MAX_SELECT_S) -> None:
        """One pass: physics up to now, timeouts, due telemetry, then wait for input."""
        self.advance()
        wait = min(max_wait_s, max(0.0, self.clock.wall_delay_s(self._next_deadline_s())))
        sockets = [s for link in self._links for s in link.channel.sockets()]
        try:
            ready, _, _ = select.select(sockets, [], [], wait)
        except (OSError, ValueError):  # a socket closed under us (shutdown)
            return
        if ready:
            self._read(ready)

    def advance(self) -> None:
        now = self.clock.now_s()
        if now - self._sim_s > MAX_LAG_WALL_S * self.clock.time_scale:
            self.clock.slip(now - self._sim_s - self.dt_s)
            self.counters["clock_slips"] += 1
            now = self.clock.now_s()
        stepped = False
        while self._sim_s + self.dt_s <= now:
            self._navigate()
            self.backend.step(self.dt_s)
            self._sim_s += self.dt_s
            stepped = True
        if stepped:
            self._state = self.backend.state()
            self._check_setpoint_timeout()
        self._send_due()

    def _next_deadline_s(self) -> float:
        deadline = self._sim_s + self.dt_s
        for link in self._links:
            deadline = min(deadline, link.next_heartbeat_s, *link.next_due_s.values())
        return deadline

    def _read(self, ready) -> None:
        for link in self._links:
            for sock in link.channel.sockets():
                if sock in ready:
                    for msg, peer in link.channel.receive(sock):
                        self._handle(link, msg, peer)

    # --- sending --------------------------------------------------------------------------
    def _send_due(self) -> None:
        now_wall = time.monotonic()
        held = self.clock.paused
        for link in self._links:
            if not link.channel.has_peers():
                continue
            if self._sim_s >= link.next_heartbeat_s or now_wall - link.last_heartbeat_wall >= 1.0:
                self._send_heartbeat(link, now_wall)
            for msgid, interval in link.intervals_s.items():
                if interval <= 0:
                    continue
                if held:  # simulated time stands still: keep streaming the initial state on the wall clock
                    due = link.held_due_wall.get(msgid, now_wall)
                    if now_wall >= due:
                        link.channel.send(self._telemetry(msgid))
                        link.held_due_wall[msgid] = max(due + interval, now_wall)
                    continue
                due = link.next_due_s.get(msgid, self._sim_s)
                if self._sim_s >= due:
                    link.channel.send(self._telemetry(msgid))
                    # Keep the phase, but never queue a burst after a stall.
                    link.next_due_s[msgid] = max(due + interval, self._sim_s)

    def _send_heartbeat(self, link: _Link, now_wall: float) -> None:
        base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if self._mode == MODES["MANUAL"]:
            base |= M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        elif self._mode == MODES["FBWA"]:
            base |= M.MAV_MODE_FLAG_STABILIZE_ENABLED
        else:
            base |= M.MAV_MODE_FLAG_GUIDED_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED
        if self._armed:
            base |= M.MAV_MODE_FLAG_SAFETY_ARMED
        status = M.MAV_STATE_ACTIVE if self._armed else M.MAV_STATE_STANDBY
        msg = M.MAVLink_heartbeat_message(
            M.MAV_TYPE_FIXED_WING, M.MAV_AUTOPILOT_ARDUPILOTMEGA, base, self._mode, status, 3
        )
        link.channel.send(msg)
        link.next_heartbeat_s = self._sim_s + 1.0
        link.last_heartbeat_wall = now_wall

    def _broadcast(self, msg) -> None:
        for link in self._links:
            link.channel.send(msg)

    def statustext(self, severity: int, text: str) -> None:
        """Tell every link (ground stations show these to the operator)."""
        self._broadcast(M.MAVLink_statustext_message(severity, text[:50].encode(), 0, 0))

    def _boot_ms(self) -> int:
        return int(self._sim_s * 1000.0) & 0xFFFFFFFF

    def _telemetry(self, msgid: int):
        s = self._state
        t_ms = self._boot_ms()
        heading_cdeg = int(round(math.degrees(s.yaw_rad) * 100.0)) % 36000
        if msgid == M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
            return M.MAVLink_global_position_int_message(
                t_ms,
                int(round(s.lat_deg * 1e7)),
                int(round(s.lon_deg * 1e7)),
                int(round(s.alt_m * 1000.0)),
                int(round((s.alt_m - self.home[2]) * 1000.0)),
                _i16(s.vn_mps * 100.0),
                _i16(s.ve_mps * 100.0),
                _i16(s.vd_mps * 100.0),
                heading_cdeg,
            )
        if msgid == M.MAVLINK_MSG_ID_ATTITUDE:
            return M.MAVLink_attitude_message(
                t_ms, s.roll_rad, s.pitch_rad, s.yaw_rad, s.rollspeed_radps, s.pitchspeed_radps, s.yawspeed_radps
            )
        if msgid == M.MAVLINK_MSG_ID_VFR_HUD:
            throttle = int(max(0.0, min(100.0, s.throttle_pct))) if self._armed else 0
            return M.MAVLink_vfr_hud_message(
                s.airspeed_mps, s.groundspeed_mps, heading_cdeg // 100, throttle, s.alt_m, s.climb_mps
            )
        if msgid == M.MAVLINK_MSG_ID_SYS_STATUS:
            return M.MAVLink_sys_status_message(SENSORS, SENSORS, SENSORS, 100, 12600, -1, 100, 0, 0, 0, 0, 0, 0)
        if msgid == M.MAVLINK_MSG_ID_SYSTEM_TIME:
            return M.MAVLink_system_time_message(int((self._boot_unix_s + self._sim_s) * 1e6), t_ms)
        if msgid == M.MAVLINK_MSG_ID_GPS_RAW_INT:
            course = math.degrees(math.atan2(s.ve_mps, s.vn_mps)) % 360.0
            return M.MAVLink_gps_raw_int_message(
                int(self._sim_s * 1e6),
                M.GPS_FIX_TYPE_3D_FIX,
                int(round(s.lat_deg * 1e7)),
                int(round(s.lon_deg * 1e7)),
                int(round(s.alt_m * 1000.0)),
                80,
                120,
                int(round(s.groundspeed_mps * 100.0)),
                int(round(course * 100.0)) % 36000,
                14,
            )
        if msgid == M.MAVLINK_MSG_ID_HOME_POSITION:
            lat, lon, alt = self.home
            return M.MAVLink_home_position_message(
                int(round(lat * 1e7)),
                int(round(lon * 1e7)),
                int(round(alt * 1000.0)),
                0,
                0,
                0,
                [1, 0, 0, 0],
                0,
                0,
                0,
                int(self._sim_s * 1e6),
            )
        if msgid == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            caps = (
                M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | M.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                | M.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
                | M.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                | M.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
            )
            return M.MAVLink_autopilot_version_message(
                caps, FIRMWARE_VERSION, 0, 0, 0, b"circumnv", b"\0" * 8, b"\0" * 8, 0, 0, self.system_id
            )
        raise KeyError(msgid)

    # --- receiving ------------------------------------------------------------------------
    def _allow_unsigned(self, _codec, msgid: int) -> bool:
        # As ArduPilot: with signing on, only RADIO_STATUS may come unsigned.
        if msgid == M.MAVLINK_MSG_ID_RADIO_STATUS:
            return True
        self.counters["unsigned_rejected"] += 1
        if msgid == M.MAVLINK_MSG_ID_SET_ATTITUDE_TARGET:
            self.counters["unsigned_setpoints"] += 1
        return False

    def _is_duplicate(self, msg) -> bool:
        if msg.get_srcSystem() != self.system_id:
            return False
        if msg.get_srcComponent() == AUTOPILOT_COMPONENT:
            return True
        return (
            msg.get_type() == "HEARTBEAT"
            and msg.type not in NON_VEHICLE_TYPES
            and msg.autopilot != M.MAV_AUTOPILOT_INVALID
        )

    def _handle(self, link: _Link, msg, peer) -> None:
        key = (link.index, peer)
        if key in self._refused_peers:
            link.channel.counters.duplicate_system += 1
            return
        if self._is_duplicate(msg):
            self._refused_peers.add(key)
            link.channel.counters.duplicate_system += 1
            self.counters["duplicate_system"] += 1
            self.statustext(
                M.MAV_SEVERITY_CRITICAL, f"Duplicate SYSID {self.system_id} from {peer[0]}:{peer[1]}: ignored"
            )
            return
        target = getattr(msg, "target_system", 0)
        if target not in (0, self.system_id):
            link.channel.counters.other_system += 1
            return
        if getattr(msg, "target_component", 0) not in (0, AUTOPILOT_COMPONENT):
            link.channel.counters.other_system += 1
            return
        handler = self._HANDLERS.get(msg.get_type())
        if handler is not None:
            handler(self, link, msg, peer)

    def _on_command_long(self, link, msg, peer) -> None:
        cmd = Command(
            msg.command,
            (msg.param1, msg.param2, msg.param3, msg.param4),
            msg.param5,
            msg.param6,
            msg.param7,
            M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
            msg.confirmation,
        )
        self._run_command(link, msg, cmd)

    def _on_command_int(self, link, msg, peer) -> None:
        cmd = Command(msg.command, (msg.param1, msg.param2, msg.param3, msg.param4), msg.x, msg.y, msg.z, msg.frame, 0)
        self._run_command(link, msg, cmd)

    def _run_command(self, link, msg, cmd: Command) -> None:
        handler = self._COMMANDS.get(cmd.command)
        result = handler(self, link, cmd) if handler else M.MAV_RESULT_UNSUPPORTED
        ack = M.MAVLink_command_ack_message(cmd.command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent())
        link.channel.send(ack)
        followup = getattr(self, "_followup", None)
        if followup is not None:
            self._followup = None
            link.channel.send(followup)

    def _on_set_mode(self, link, msg, peer) -> None:
        result = self._set_mode_common(msg.base_mode, msg.custom_mode)
        # ArduPilot acks SET_MODE (a message, not a command) with command = its message id.
        link.channel.send(
            M.MAVLink_command_ack_message(
                M.MAVLINK_MSG_ID_SET_MODE, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
            )
        )

    def _on_set_attitude_target(self, link, msg, peer) -> None:
        if self._mode != MODES["GUIDED"]:
            # ArduPlane ignores external attitude outside GUIDED (no ACK exists for it).
            self.counters["setpoints_outside_guided"] += 1
            if self._sim_s - self._warned_outside_guided_s > 5.0:
                self._warned_outside_guided_s = self._sim_s
                self.statustext(M.MAV_SEVERITY_WARNING, f"Attitude target ignored: mode {self.mode_name}, not GUIDED")
            return
        mask = msg.type_mask
        roll = _roll_from_quaternion(msg.q)
        if not mask & ATT_IGNORE_ATTITUDE or (not mask & ATT_IGNORE_ROLL_RATE and roll is not None):
            # Full attitude (PX4 form) or ArduPlane's roll-only form: the bank is q's roll.
            if roll is None:
                self.counters["setpoints_invalid"] += 1
                return
            self.backend.command_bank(roll)
        elif not mask & ATT_IGNORE_YAW_RATE:
            if not math.isfinite(msg.body_yaw_rate):
                self.counters["setpoints_invalid"] += 1
                return
            self.backend.command_turn_rate(msg.body_yaw_rate)
        else:
            self.counters["setpoints_invalid"] += 1
            return
        self.counters["setpoints_applied"] += 1
        self._last_setpoint_s = self._sim_s
        if not self._setpoint_active:
            self._setpoint_active = True
            self.statustext(M.MAV_SEVERITY_INFO, "GUIDED: external attitude control")

    def _on_request_data_stream(self, link, msg, peer) -> None:
        streams = (
            DATA_STREAMS
            if msg.req_stream_id == M.MAV_DATA_STREAM_ALL
            else {k: v for k, v in DATA_STREAMS.items() if k == msg.req_stream_id}
        )
        rate = msg.req_message_rate if msg.start_stop else 0
        for _stream, (suffix, ids) in streams.items():
            self._params[f"SR{link.index}_{suffix}"] = float(rate)
            for msgid in ids:
                self._set_interval(link, msgid, 1.0 / rate if rate > 0 else 0.0)

    def _on_param_request_list(self, link, msg, peer) -> None:
        for name in self._param_order:
            link.channel.send(self._param_value(name))

    def _on_param_request_read(self, link, msg, peer) -> None:
        if msg.param_index >= 0:
            if msg.param_index < len(self._param_order):
                link.channel.send(self._param_value(self._param_order[msg.param_index]))
            return
        name = _param_name(msg.param_id)
        if name in self._params:
            link.channel.send(self._param_value(name))

    def _on_param_set(self, link, msg, peer) -> None:
        name = _param_name(msg.param_id)
        spec = self._param_specs.get(name)
        if spec is None:
            return  # ArduPilot ignores unknown names
        value = float(msg.param_value)
        if spec.read_only or not (math.isfinite(value) and spec.minimum <= value <= spec.maximum):
            self.statustext(
                M.MAV_SEVERITY_WARNING,
                f"Param {name} not set: {value:g} outside [{spec.minimum:g}, {spec.maximum:g}]"
                if not spec.read_only
                else f"Param {name} is read-only",
            )
            link.channel.send(self._param_value(name))
            return
        if spec.type != M.MAV_PARAM_TYPE_REAL32:
            value = float(round(value))
        self._params[name] = value
        self._apply_param(name, value)
        self._broadcast(self._param_value(name))

    def _on_mission_request_list(self, link, msg, peer) -> None:
        link.channel.send(
            M.MAVLink_mission_count_message(msg.get_srcSystem(), msg.get_srcComponent(), 0, msg.mission_type)
        )

    def _on_timesync(self, link, msg, peer) -> None:
        if msg.tc1 == 0:
            link.channel.send(M.MAVLink_timesync_message(int(self._sim_s * 1e9), msg.ts1))

    _HANDLERS = {
        "COMMAND_LONG": _on_command_long,
        "COMMAND_INT": _on_command_int,
        "SET_MODE": _on_set_mode,
        "SET_ATTITUDE_TARGET": _on_set_attitude_target,
        "REQUEST_DATA_STREAM": _on_request_data_stream,
        "PARAM_REQUEST_LIST": _on_param_request_list,
        "PARAM_REQUEST_READ": _on_param_request_read,
        "PARAM_SET": _on_param_set,
        "MISSION_REQUEST_LIST": _on_mission_request_list,
        "TIMESYNC": _on_timesync,
    }

    # --- commands (results as ArduPilot's GCS_MAVLINK / GCS_MAVLINK_Plane give them) -------
    def _cmd_arm_disarm(self, link, cmd: Command) -> int:
        p1, p2 = cmd.params[0], cmd.params[1]
        if p1 == 1.0:
            if not self._armed:
                self._armed = True
                self.statustext(M.MAV_SEVERITY_INFO, "Throttle armed")
                if self.clock.paused:
                    self._release_hold()
            return M.MAV_RESULT_ACCEPTED
        if p1 == 0.0:
            if not self._armed:
                return M.MAV_RESULT_ACCEPTED
            # ArduPlane refuses a GCS disarm while flying unless forced; our aircraft always flies.
            if p2 != FORCE_DISARM_MAGIC:
                self.statustext(M.MAV_SEVERITY_WARNING, "Disarm refused: flying (force with 21196)")
                return M.MAV_RESULT_FAILED
            self._armed = False
            self.statustext(M.MAV_SEVERITY_INFO, "Throttle disarmed")
            return M.MAV_RESULT_ACCEPTED
        return M.MAV_RESULT_UNSUPPORTED

    def _cmd_do_set_mode(self, link, cmd: Command) -> int:
        return self._set_mode_common(int(cmd.params[0]), int(cmd.params[1]))

    def _set_mode_common(self, base_mode: int, custom_mode: int) -> int:
        if not base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return M.MAV_RESULT_DENIED
        if custom_mode not in MODE_NAMES:
            return M.MAV_RESULT_FAILED  # ArduPilot: set_mode() failed
        self._enter_mode(custom_mode)
        return M.MAV_RESULT_ACCEPTED

    def _cmd_set_message_interval(self, link, cmd: Command) -> int:
        msgid, interval_us = int(cmd.params[0]), int(cmd.params[1])
        if msgid not in DEFAULT_STREAM_HZ:
            return M.MAV_RESULT_FAILED
        if interval_us == 0:
            interval = 1.0 / DEFAULT_STREAM_HZ[msgid]
        elif interval_us == -1:
            interval = 0.0
        elif interval_us < 0:
            return M.MAV_RESULT_FAILED
        else:
            interval = min(max(interval_us, 1000), 60_000_000) * 1e-6
        self._set_interval(link, msgid, interval)
        return M.MAV_RESULT_ACCEPTED

    def _cmd_get_message_interval(self, link, cmd: Command) -> int:
        msgid = int(cmd.params[0])
        if msgid not in DEFAULT_STREAM_HZ:
            return M.MAV_RESULT_FAILED
        interval = link.intervals_s.get(msgid, 0.0)
        self._followup = M.MAVLink_message_interval_message(msgid, int(interval * 1e6) if interval > 0 else -1)
        return M.MAV_RESULT_ACCEPTED

    def _cmd_request_message(self, link, cmd: Command) -> int:
        msgid = int(cmd.params[0])
        try:
            self._followup = self._telemetry(msgid)
        except KeyError:
            return M.MAV_RESULT_FAILED
        return M.MAV_RESULT_ACCEPTED

    def _cmd_request_autopilot_capabilities(self, link, cmd: Command) -> int:
        self._followup = self._telemetry(M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
        return M.MAV_RESULT_ACCEPTED

    def _cmd_guided_change_speed(self, link, cmd: Command) -> int:
        if self._mode != MODES["GUIDED"]:
            return M.MAV_RESULT_FAILED
        if int(cmd.params[0]) != M.SPEED_TYPE_AIRSPEED:
            return M.MAV_RESULT_DENIED
        speed = cmd.params[1]
        if not (self._params["AIRSPEED_MIN"] <= speed <= self._params["AIRSPEED_MAX"]):
            return M.MAV_RESULT_FAILED  # ArduPlane: handle_change_airspeed() refused it
        self.backend.command_airspeed(speed)
        return M.MAV_RESULT_ACCEPTED

    def _cmd_do_change_speed(self, link, cmd: Command) -> int:
        if self._mode not in (MODES["GUIDED"], MODES["AUTO"]):
            return M.MAV_RESULT_FAILED
        speed_type, speed = int(cmd.params[0]), cmd.params[1]
        if speed_type not in (M.SPEED_TYPE_AIRSPEED, M.SPEED_TYPE_GROUNDSPEED) or not (
            self._params["AIRSPEED_MIN"] <= speed <= self._params["AIRSPEED_MAX"]
        ):
            return M.MAV_RESULT_FAILED
        self.backend.command_airspeed(speed)
        return M.MAV_RESULT_ACCEPTED

    def _cmd_guided_change_altitude(self, link, cmd: Command) -> int:
        if self._mode != MODES["GUIDED"]:
            return M.MAV_RESULT_FAILED
        if cmd.z in (-1.0, 0.0) or not math.isfinite(cmd.z):
            return M.MAV_RESULT_DENIED
        if cmd.frame in ALT_FRAMES_RELATIVE:
            alt = self.home[2] + cmd.z
        elif cmd.frame in ALT_FRAMES_ABSOLUTE:
            alt = cmd.z
        else:
            return M.MAV_RESULT_DENIED
        self.backend.command_altitude(alt)
        return M.MAV_RESULT_ACCEPTED

    def _cmd_loiter_unlim(self, link, cmd: Command) -> int:
        self._enter_mode(MODES["LOITER"])
        return M.MAV_RESULT_ACCEPTED

    def _cmd_rtl(self, link, cmd: Command) -> int:
        self._enter_mode(MODES["RTL"])
        return M.MAV_RESULT_ACCEPTED

    _COMMANDS = {
        M.MAV_CMD_COMPONENT_ARM_DISARM: _cmd_arm_disarm,
        M.MAV_CMD_DO_SET_MODE: _cmd_do_set_mode,
        M.MAV_CMD_SET_MESSAGE_INTERVAL: _cmd_set_message_interval,
        M.MAV_CMD_GET_MESSAGE_INTERVAL: _cmd_get_message_interval,
        M.MAV_CMD_REQUEST_MESSAGE: _cmd_request_message,
        M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: _cmd_request_autopilot_capabilities,
        MAV_CMD_GUIDED_CHANGE_SPEED: _cmd_guided_change_speed,
        MAV_CMD_GUIDED_CHANGE_ALTITUDE: _cmd_guided_change_altitude,
        M.MAV_CMD_DO_CHANGE_SPEED: _cmd_do_change_speed,
        M.MAV_CMD_NAV_LOITER_UNLIM: _cmd_loiter_unlim,
        M.MAV_CMD_NAV_RETURN_TO_LAUNCH: _cmd_rtl,
    }

    # --- parameters -----------------------------------------------------------------------
    def _param_value(self, name: str):
        spec = self._param_specs[name]
        return M.MAVLink_param_value_message(
            name.encode(), self._params[name], spec.type, len(self._param_order), self._param_order.index(name)
        )

    def _apply_param(self, name: str, value: float) -> None:
        if name in ("ROLL_LIM_LFT_DEG", "ROLL_LIM_RGT_DEG"):
            self.backend.set_bank_limits(
                math.radians(self._params["ROLL_LIM_LFT_DEG"]), math.radians(self._params["ROLL_LIM_RGT_DEG"])
            )
        elif name == "AIRSPEED_CRUISE":
            self.backend.command_airspeed(value)
        elif name.startswith("SR"):
            index, suffix = name[2:].split("_", 1)
            link = self._links[int(index)]
            for _stream, (group, ids) in DATA_STREAMS.items():
                if group == suffix:
                    for msgid in ids:
                        self._set_interval(link, msgid, 1.0 / value if value > 0 else 0.0)

    def _initial_bank_limits_deg(self) -> tuple[float, float]:
        limits = getattr(self.backend, "limits", None)
        if limits is not None:
            return math.degrees(limits.bank_left_rad), math.degrees(limits.bank_right_rad)
        initial = getattr(self.backend, "initial", None) or getattr(self.backend, "_initial", None)
        if initial is not None:
            return math.degrees(initial.bank_left_limit_rad), math.degrees(initial.bank_right_limit_rad)
        return 45.0, 45.0

    def _set_interval(self, link: _Link, msgid: int, interval_s: float) -> None:
        link.intervals_s[msgid] = interval_s
        link.next_due_s[msgid] = self._sim_s

    # --- modes and navigation -------------------------------------------------------------
    def _enter_mode(self, mode: int) -> None:
        s = self._state
        here = (s.lat_deg, s.lon_deg, s.alt_m)
        if mode in (MODES["RTL"], MODES["AUTO"]):  # AUTO with no mission: circle home
            self._loiter_centre = self.home[:2] + (s.alt_m,)
        elif mode in (MODES["LOITER"], MODES["GUIDED"]):
            self._loiter_centre = here
        if mode == MODES["GUIDED"] and self._mode != MODES["GUIDED"]:
            self._setpoint_active = False
        changed = mode != self._mode
        self._mode = mode
        self._next_nav_s = self._sim_s
        if changed:
            now_wall = time.monotonic()
            for link in self._links:
                if link.channel.has_peers():
                    self._send_heartbeat(link, now_wall)

    def _release_hold(self) -> None:
        """First ARM under ``hold_until_armed``: the flight (and its clock) starts now, at t = 0."""
        self.clock.resume()
        for link in self._links:
            link.held_due_wall.clear()
            link.next_due_s = {msgid: self._sim_s for msgid in link.next_due_s}
        self.statustext(M.MAV_SEVERITY_INFO, "Armed: simulation clock running")

    def _check_setpoint_timeout(self) -> None:
        if not self._setpoint_active or self._mode != MODES["GUIDED"]:
            return
        if self._sim_s - self._last_setpoint_s > SETPOINT_TIMEOUT_S:
            self._setpoint_active = False
            s = self._state
            self._loiter_centre = (s.lat_deg, s.lon_deg, s.alt_m)
            self._next_nav_s = self._sim_s
            self.counters["setpoint_timeouts"] += 1
            self.statustext(
                M.MAV_SEVERITY_WARNING, f"GUIDED: no attitude target for {SETPOINT_TIMEOUT_S:g} s, loitering"
            )

    @property
    def loitering(self) -> bool:
        """True while the autopilot flies its own loiter (not external setpoints)."""
        return self._mode in (MODES["LOITER"], MODES["RTL"], MODES["AUTO"]) or (
            self._mode == MODES["GUIDED"] and not self._setpoint_active
        )

    def _navigate(self) -> None:
        if self._sim_s < self._next_nav_s:
            return
        self._next_nav_s = self._sim_s + NAV_PERIOD_S
        mode = self._mode
        if mode in (MODES["MANUAL"], MODES["FBWA"]):
            self.backend.command_bank(0.0)
            return
        left = math.radians(self._params["ROLL_LIM_LFT_DEG"])
        right = math.radians(self._params["ROLL_LIM_RGT_DEG"])
        if mode == MODES["CIRCLE"]:
            # ArduPlane CIRCLE: a gentle constant-bank turn; we turn toward the stronger side.
            self.backend.command_bank(-left / 3 if left >= right else right / 3)
            return
        if not self.loitering:
            return
        s = self._state
        direction, radius = loiter.loiter_plan(self._params["WP_LOITER_RAD"], s.airspeed_mps, left, right)
        lat0, lon0, alt0 = self._loiter_centre
        east, north, _ = pymap3d.geodetic2enu(s.lat_deg, s.lon_deg, s.alt_m, lat0, lon0, alt0)
        course = math.atan2(s.vn_mps, s.ve_mps)
        u = float(loiter.loiter_turn_rate((east, north), course, s.groundspeed_mps, radius, direction))
        self.backend.command_turn_rate(-u)  # MAVLink yaw rate is + clockwise


def serve_many(endpoints: list[VehicleEndpoint], stop: threading.Event, max_wait_s: float = MAX_SELECT_S) -> None:
    """Serve several endpoints from one thread (one core): one ``select`` over all their sockets."""
    for endpoint in endpoints:
        endpoint.clock.restart()
    by_socket = {}
    try:
        while not stop.is_set():
            for endpoint in endpoints:
                endpoint.advance()
            wait = max_wait_s
            for endpoint in endpoints:
                wait = min(wait, max(0.0, endpoint.clock.wall_delay_s(endpoint._next_deadline_s())))
            by_socket = {s: e for e in endpoints for link in e._links for s in link.channel.sockets()}
            try:
                ready, _, _ = select.select(list(by_socket), [], [], wait)
            except (OSError, ValueError):
                return
            for sock in ready:
                by_socket[sock]._read([sock])
    finally:
        for endpoint in endpoints:
            endpoint.close()


def _roll_from_quaternion(q) -> float | None:
    """Roll (rad) of a unit quaternion ``(w, x, y, z)``; None if q is not one."""
    w, x, y, z = q
    norm2 = w * w + x * x + y * y + z * z
    if not math.isfinite(norm2) or abs(norm2 - 1.0) > 0.05:
        return None
    return math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))


def _i16(value: float) -> int:
    return int(max(-32768, min(32767, round(value))))


def _param_name(raw) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return raw.split("\0", 1)[0].strip()
