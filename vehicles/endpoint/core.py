"""The vehicle-side MAVLink endpoint: an ArduPlane-flavoured autopilot around a physics backend.

This module is the loop, the dispatch and the state; each concern lives in its own module:
the message handlers (:mod:`.messages`), modes and arming (:mod:`.modes`), the command table
(:mod:`.commands`), fence and failsafe decisions (:mod:`.safety`), parameters
(:mod:`.params`), stream scheduling (:mod:`.streams`), telemetry encoders (:mod:`.telemetry`),
peer bookkeeping (:mod:`.peers`) and the autopilot's own navigation (:mod:`.navigation`).
Physics only through ``PhysicsBackend``.

Clocks: physics, streams, stamps and the setpoint timeout run on the scaled clock of docs/ARCHITECTURE.md#time;
heartbeats go out once per simulated second but at least once per wall second, so link-loss
detection (wall clock) never depends on the time scale.

``hold_until_armed``: like a SITL aircraft on the ground, the simulated clock and the physics
stand still (at t = 0, the initial state) until the first ARM; heartbeats, commands, parameters
and the telemetry streams (at their rates in wall seconds, all stamped t = 0) carry on, so a
ground station or an agent sees the aircraft waiting where its scenario puts it.
"""

import logging
import math
import threading
import time
from pathlib import Path

from vehicles.arduplane import (
    CN_ROLL_LEFT,
    CN_ROLL_RIGHT,
    CN_STEER_OWNER,
    FENCE_POLYGON_BIT,
    FENCE_REPORT,
    FENCE_TYPES,
)
from vehicles.backend import BackendState, PhysicsBackend
from vehicles.clock import ScaledClock
from vehicles.errors import VehicleConfigError
from vehicles.geodesy import LocalFrame
from vehicles.mavlink_fastpath import FastPath
from vehicles.mavlink_io import Channel, new_codec
from vehicles.mavlink_profile import (
    AUTOPILOT_COMPONENT,
    FAST_PATH_MESSAGES,
    MODE_NAMES,
    MODES,
    SETPOINT_TIMEOUT_S,
)
from vehicles.mavlink_profile import mavlink as M
from vehicles.tlog import TlogWriter, VehicleClock

from . import modes, telemetry
from .checks import SafetyChecks
from .navigation import Navigator
from .params import ParamStore, initial_values, param_specs
from .peers import PeerBook, SteeringOwner
from .safety import Failsafes
from .serving import Link, LinkIO, Serving
from .streams import LinkStreams

log = logging.getLogger(__name__)


class VehicleEndpoint(Serving, LinkIO, SafetyChecks):
    """One aircraft behind one or more MAVLink links, behaving as ArduPlane 4.6 does
    (``docs/reference/arduplane.md`` lists each behaviour with its source).

    ``home`` is ``(lat_deg, lon_deg, alt_m)``: RTL's loiter centre and the zero of
    ``relative_alt``. ``profile``: "arduplane" (ArduPlane's parameters plus our ``CN_*``
    extensions: asymmetric bank limits, steering ownership) or "strict" (ArduPlane's only).
    Call ``run(stop_event)`` (blocking) or ``start()``/``stop()`` (thread).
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
        profile: str = "arduplane",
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
        self.profile = profile
        self.backend = backend
        self.home = tuple(float(v) for v in home)
        self._home_frame = LocalFrame(*self.home)  # the fence is tested in ENU about home
        self.clock = ScaledClock(time_scale, paused=hold_until_armed)
        self.dt_s = 1.0 / physics_hz
        self.signing_key = signing_key
        self.counters: dict[str, int] = dict.fromkeys(
            (
                "setpoints_applied", "setpoints_outside_guided", "setpoints_invalid", "setpoints_not_steering",
                "unsigned_rejected", "unsigned_setpoints", "setpoint_timeouts", "duplicate_system", "clock_slips",
                "setpoints_not_owner", "commands_refused", "params_refused", "handler_errors", "failsafe_short",
                "failsafe_long", "failsafe_gcs", "fence_breaches",
            ),
            0,
        )  # fmt: skip
        self._sim_s = 0.0
        self._state_cache: BackendState | None = backend.state()
        self._mode = MODES[initial_mode]
        self._mode_reason = "initial"
        self._armed = False
        self._setpoint_active = False
        self._nav = Navigator(backend, self.home, self._state)
        self._peers = PeerBook(system_id)
        self._owner = SteeringOwner(SETPOINT_TIMEOUT_S)
        self._failsafes = Failsafes()
        self._saved_mode = self._mode
        self._breach = None  # the fence breach in force (safety.Breach) or None
        self._breach_time_ms = 0
        self._next_fence_s = 0.0
        self._warned_outside_guided_s = -math.inf
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._boot_unix_s = time.time()

        speed = self._state.airspeed_mps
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
            self._links.append(Link(index, channel, LinkStreams.at_rates(self.stream_hz)))
        left_deg, right_deg = (math.degrees(a) for a in backend.physical_bank_limits())
        specs = param_specs(len(urls), left_deg, right_deg, profile)
        values = initial_values(
            specs, system_id, (left_deg, right_deg), speed, airspeed_range_mps or (0.5 * speed, 1.5 * speed)
        )
        values["WP_LOITER_RAD"] = float(loiter_radius_m)
        self.params = ParamStore(specs, values)
        if initial_params:
            reason = self.params.set_many(initial_params)
            if reason is not None:
                self.close()
                raise VehicleConfigError(f"vehicle {system_id} parameters: {reason}")
        self.apply_bank_limits()
        if tlog_dir is not None:
            # Stamped like its SYSTEM_TIME: boot epoch + simulated seconds (vehicles.tlog).
            clock = VehicleClock(lambda: self._sim_s, epoch_s=self._boot_unix_s)
            self.tlog = TlogWriter.numbered(tlog_dir, "vehicle", system_id, clock)
            for link in self._links:
                link.channel.recorder = self.tlog
        self.start_mode(self._mode)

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
        return self._mode in modes.SELF_LOITER_MODES or (
            self._mode == modes.GUIDED and not self._nav.guided.roll_forced(self._sim_s)
        )

    @property
    def guided_target(self) -> tuple[float, float, float, float, bool]:
        """``(lat_deg, lon_deg, alt_m, radius_m, ccw)`` the aircraft flies to and loiters about in
        GUIDED without setpoints (radius resolved: WP_LOITER_RAD when none was set)."""
        g = self._nav.guided
        return g.lat_deg, g.lon_deg, g.alt_m, g.loiter_radius(self.params["WP_LOITER_RAD"]), g.ccw

    @property
    def guided(self):
        """The GUIDED state (:class:`.guided.GuidedState`) the command handlers change."""
        return self._nav.guided

    @property
    def failsafe(self) -> str:
        """ArduPlane's failsafe state: "none", "short", "long" (RC) or "gcs"."""
        return self._failsafes.state

    @property
    def steering_owner(self) -> tuple[int, int] | None:
        """``(system, component)`` that owns GUIDED steering now, or None (also our read-only
        parameter CN_STEER_OWNER = sysid*256+compid, which a second agent reads before it
        steers). Always None in the strict profile: ArduPlane has no steering ownership."""
        return self._owner.current(self._sim_s)

    @property
    def extensions(self) -> bool:
        """True when the vehicle has our CN_* extensions (the "arduplane" profile)."""
        return CN_STEER_OWNER in self.params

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
        p = self.params
        present = int(p["FENCE_TYPE"]) & (FENCE_TYPES & ~FENCE_POLYGON_BIT) != 0  # no polygon is ever loaded
        fence = telemetry.FenceView(
            present=present,
            enabled=present and p["FENCE_ENABLE"] == 1 and p["FENCE_ACTION"] != FENCE_REPORT,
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
        return self.encoders[msgid](self.snapshot())

    def set_armed(self, armed: bool) -> None:
        if armed == self._armed:
            return
        self._armed = armed
        self.statustext(M.MAV_SEVERITY_INFO, "Throttle armed" if armed else "Throttle disarmed")
        if armed and self.clock.paused:
            self._release_hold()

    def enter_mode(self, mode: int, reason: str = "command") -> None:
        """Switch to ``mode``; nothing happens when already in it (ArduPlane/system.cpp
        ``Plane::set_mode``: "don't switch modes if we are already in the correct mode"), so a
        repeated GUIDED keeps its target and radius."""
        if mode == self._mode:
            return
        self.start_mode(mode)
        self._mode_reason = reason
        now_wall = time.monotonic()
        for link in self._links:
            if link.channel.has_peers():
                link.channel.send_many(self._heartbeat(link, now_wall))

    def start_mode(self, mode: int) -> None:
        """What entering ``mode`` does (each mode's ``_enter``), also to re-fly RTL after its
        parameters change."""
        s = self._state
        if mode == modes.RTL:
            self._nav.loiter_home(s, self._sim_s, self.params["RTL_RADIUS"])
            self._rtl_altitude()
        elif mode == modes.AUTO:  # AUTO with no mission: circle home
            self._nav.loiter_home(s, self._sim_s)
        elif mode in (modes.LOITER, modes.CIRCLE):
            self._nav.loiter_here(s, self._sim_s, self.params["WP_LOITER_RAD"])
            self._nav.command_altitude(s.alt_m)
        elif mode == modes.GUIDED:
            self._nav.guided.enter(s.lat_deg, s.lon_deg, s.alt_m, self.params["WP_LOITER_RAD"])
            self._setpoint_active = False
        self._nav.next_s = self._sim_s
        if mode != modes.GUIDED:
            self._owner.release()  # a new GUIDED session starts with nobody owning steering
        self._mode = mode

    def apply_bank_limits(self) -> None:
        """Fly within the tighter of ROLL_LIMIT_DEG (ArduPlane's symmetric limit, mode_guided.cpp
        clamps a forced roll to it) and our CN_ROLL_LFT/RGT_DEG per side; the backend's
        physical limits still clip."""
        p = self.params
        phys_left, phys_right = self.backend.physical_bank_limits()
        symmetric = math.radians(p["ROLL_LIMIT_DEG"])
        left, right = min(symmetric, phys_left), min(symmetric, phys_right)
        if CN_ROLL_LEFT in p:
            left, right = min(left, math.radians(p[CN_ROLL_LEFT])), min(right, math.radians(p[CN_ROLL_RIGHT]))
        self._bank_limits = (max(left, 1e-3), max(right, 1e-3))
        self.backend.set_bank_limits(*self._bank_limits)

    def set_stream_interval(self, link: Link, msgid: int, interval_s: float) -> None:
        link.streams.set_interval(msgid, interval_s, self._sim_s)

    def steer(self, sender: tuple[int, int], roll: float | None, pitch: float | None, valid: bool) -> None:
        """A SET_ATTITUDE_TARGET from ``sender``, read as ArduPlane reads it
        (ArduPlane/GCS_MAVLink_Plane.cpp ``handle_set_attitude_target``): only in GUIDED; ``roll``
        and ``pitch`` are the axes its mask forces (None: not forced; body rates are never
        read). A message that forces no roll does not steer and is no proof of life. Ours (CN
        extensions): one steering owner; a non-unit or non-finite quaternion is dropped."""
        if self._mode != modes.GUIDED:
            # ArduPlane ignores external attitude outside GUIDED (no ACK exists for it).
            self.counters["setpoints_outside_guided"] += 1
            if self._sim_s - self._warned_outside_guided_s > 5.0:
                self._warned_outside_guided_s = self._sim_s
                self.statustext(M.MAV_SEVERITY_WARNING, f"Attitude target ignored: mode {self.mode_name}, not GUIDED")
            return
        if roll is None and pitch is None and valid:
            self.counters["setpoints_not_steering"] += 1
            return
        if self.extensions and not self._owner.claim(sender, self._sim_s):
            self.counters["setpoints_not_owner"] += 1
            if self._owner.first_refusal(sender):
                o = self._owner.owner
                self.statustext(
                    M.MAV_SEVERITY_WARNING, f"Steering owned by {o[0]}:{o[1]}; {sender[0]}:{sender[1]} ignored"
                )
            return
        if not valid:
            self.counters["setpoints_invalid"] += 1
            return
        g = self._nav.guided
        if pitch is not None:
            g.force_pitch(pitch, self._sim_s)
        if roll is None:
            return
        left, right = self._bank_limits
        g.force_roll(max(-left, min(right, roll)), self._sim_s)  # mode_guided.cpp: clamped to the roll limit
        self.backend.command_bank(g.roll_rad)
        self.counters["setpoints_applied"] += 1
        if self.extensions:
            self.params.force(CN_STEER_OWNER, float(SteeringOwner.code(sender)))
        if not self._setpoint_active:
            self._setpoint_active = True
            self.statustext(M.MAV_SEVERITY_INFO, "GUIDED: external attitude control")

    def gcs_heartbeat(self, system: int) -> None:
        """A HEARTBEAT from ``system``: only SYSID_MYGCS's reset the GCS failsafe timer
        (GCS_Common.cpp ``GCS_MAVLINK::handle_heartbeat``)."""
        if system == int(self.params["SYSID_MYGCS"]):
            self._failsafes.gcs_heartbeat(self._sim_s)

    def set_rc_link(self, ok: bool) -> None:
        """Emulate the RC receiver's link (a fault hook: our aircraft carry no real receiver;
        its link is healthy unless told otherwise). Lost with THR_FAILSAFE 1 -> ArduPlane's
        short, then long failsafe."""
        self._failsafes.rc(bool(ok), self._sim_s)

    # --- modes and timeouts ---------------------------------------------------------------
    def _check_setpoint_timeout(self) -> None:
        """3 s without a forced roll: ArduPlane navigates to the GUIDED target and loiters there
        (mode_guided.cpp ``ModeGuided::update`` -> ``calc_nav_roll``); the navigator does that by
        itself, this only announces it (ArduPlane says nothing; the STATUSTEXT is ours)."""
        if not self._setpoint_active or self._mode != modes.GUIDED:
            return
        if not self._nav.guided.roll_forced(self._sim_s):
            self._setpoint_active = False
            self.counters["setpoint_timeouts"] += 1
            self.statustext(
                M.MAV_SEVERITY_WARNING, f"No attitude for {SETPOINT_TIMEOUT_S:g} s: loitering at GUIDED target"
            )

    def _check_owner(self) -> None:
        """Keep CN_STEER_OWNER true: an owner silent for the timeout no longer owns."""
        if not self.extensions:
            return
        code = float(SteeringOwner.code(self._owner.current(self._sim_s)))
        if self.params[CN_STEER_OWNER] != code:
            self.params.force(CN_STEER_OWNER, code)
