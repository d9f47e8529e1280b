"""The ``px4`` profile of the vehicle endpoint: a PX4 fixed-wing (v1.14+) around the same physics,
loop, streams and links as the ArduPlane profile (:class:`vehicles.endpoint.VehicleEndpoint`).

What differs is PX4's, each with its source in ``docs/reference/px4.md``: HEARTBEAT autopilot 12
with PX4's custom-mode encoding, PX4's modes and parameters, OFFBOARD and its proof of life,
the offboard-loss fallback (COM_OF_LOSS_T, COM_OBL_RC_ACT), PX4's command table (no 43000-43002)
and arming. The shared navigator flies each PX4 mode as the ArduPlane behaviour that matches it
(:data:`facts.BEHAVIOUR`); ArduPlane's RC/GCS failsafes and geofence are not PX4's and are off.
"""

import math
import time

from vehicles.endpoint import VehicleEndpoint
from vehicles.endpoint import telemetry as ap_telemetry
from vehicles.endpoint.messages import euler_from_quaternion
from vehicles.errors import VehicleConfigError
from vehicles.mavlink_profile import MODE_NAMES as AP_MODE_NAMES
from vehicles.mavlink_profile import mavlink as M

from . import facts, handlers, offboard, streams
from .failsafe import Px4Failsafes
from .params import Px4ParamStore, initial_values, param_specs

# HEARTBEAT base_mode flags per behaviour (src/modules/mavlink/streams/HEARTBEAT.hpp sets
# CUSTOM_MODE_ENABLED always, SAFETY_ARMED when armed, and the MANUAL/STABILIZE/GUIDED/AUTO
# flags from vehicle_control_mode; ours by mode).
_FLAGS = {
    "MANUAL": M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED,
    "STABILIZED": M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED,
    "ALTCTL": M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED,
    "POSCTL": M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED,
    "AUTO.LOITER": M.MAV_MODE_FLAG_AUTO_ENABLED | M.MAV_MODE_FLAG_GUIDED_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED,
    "AUTO.RTL": M.MAV_MODE_FLAG_AUTO_ENABLED | M.MAV_MODE_FLAG_GUIDED_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED,
    "OFFBOARD": M.MAV_MODE_FLAG_GUIDED_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED,
}


REFLY_S = 1.0  # the last attitude is re-commanded this often while it is the one flown


class Px4Endpoint(VehicleEndpoint):
    """One aircraft behaving as a PX4 fixed-wing. ``initial_mode`` is a PX4 mode name
    (default STABILIZED: wings level); ``initial_params`` use PX4's names."""

    handlers = handlers.HANDLERS
    stream_hz = streams.STREAM_HZ  # WIND_COV (PX4's wind) in place of ArduPilot's WIND
    encoders = streams.ENCODERS

    def __init__(self, backend, *, initial_mode: str = "STABILIZED", initial_params=None, profile="px4", **kw):
        name = initial_mode.upper()
        if name not in facts.MODES:
            raise VehicleConfigError(f"initial mode {initial_mode!r}: choose from {', '.join(facts.MODES)}")
        self._px4_mode = facts.MODES[name]
        self.proof = offboard.ProofOfLife()
        self._thrust: float = 0.0  # the last OFFBOARD thrust
        self._attitude: tuple[float, float] | None = None  # (roll, pitch) of the last attitude setpoint
        self._gf_breached = False
        self._links_failsafe = Px4Failsafes()
        behaviour = AP_MODE_NAMES[facts.BEHAVIOUR[self._px4_mode]]
        super().__init__(backend, initial_mode=behaviour, profile="strict", **kw)
        self.profile = "px4"
        self.counters.update(
            dict.fromkeys(("offboard_losses", "setpoints_ignored_mask", "setpoints_body_rate", "failsafe_rc"), 0)
        )
        left, right = (math.degrees(a) for a in backend.physical_bank_limits())
        speed = self._state.airspeed_mps
        lo_hi = kw.get("airspeed_range_mps") or (0.5 * speed, 1.5 * speed)
        specs = param_specs(max(left, right))
        values = initial_values(self.system_id, (left, right), speed, lo_hi)
        values["NAV_LOITER_RAD"] = float(min(1000.0, max(25.0, kw.get("loiter_radius_m", 80.0))))
        self.params = Px4ParamStore(specs, values)
        if initial_params:
            reason = self.params.set_many(initial_params)
            if reason is not None:
                self.close()
                raise VehicleConfigError(f"vehicle {self.system_id} parameters: {reason}")
        self.apply_bank_limits()
        self.start_mode(self._mode)

    # --- state ------------------------------------------------------------------------------
    @property
    def px4_mode(self) -> int:
        """HEARTBEAT.custom_mode: PX4's main mode << 16 | sub mode << 24."""
        return self._px4_mode

    @property
    def mode_name(self) -> str:
        return facts.MODE_NAMES[self._px4_mode]

    @property
    def autopilot(self) -> int:
        return M.MAV_AUTOPILOT_PX4

    def mode_available(self, custom: int) -> bool:
        """Commander's mode requirements: OFFBOARD needs a fresh offboard signal
        (``mode_req_offboard_signal``, offboardCheck.cpp); the others ours always meet."""
        if custom != facts.OFFBOARD:
            return True
        return self.proof.fresh(self._sim_s, self.params["COM_OF_LOSS_T"])

    # --- modes ------------------------------------------------------------------------------
    def enter_px4_mode(self, custom: int, reason: str = "command") -> None:
        if reason == "command":
            self._links_failsafe.user_mode_change()  # the user's mode clears a failsafe action
        if custom == self._px4_mode:
            return
        behaviour = facts.BEHAVIOUR[custom]
        if self._px4_mode == facts.OFFBOARD:
            self._attitude = None  # leaving OFFBOARD: TECS flies trim speed again
            self.backend.command_airspeed(self.params["FW_AIRSPD_TRIM"])
        self._px4_mode = custom
        if behaviour != self._mode:
            self.start_mode(behaviour)
        self._mode_reason = reason
        now_wall = time.monotonic()
        for link in self._links:
            if link.channel.has_peers():
                link.channel.send_many(self._heartbeat(link, now_wall))

    def enter_mode(self, mode: int, reason: str = "command") -> None:
        """What the shared core asks for (an ArduPlane-numbered behaviour) in PX4's mode for it."""
        self.enter_px4_mode(facts.PX4_MODE_OF[mode], reason)

    def _heartbeat(self, link, now_wall: float) -> list:
        name = self.mode_name
        base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | _FLAGS[name]
        if self._armed:
            base |= M.MAV_MODE_FLAG_SAFETY_ARMED
        status = M.MAV_STATE_ACTIVE if self._armed else M.MAV_STATE_STANDBY
        if (self._mode_reason == "offboard_loss" and name != "OFFBOARD") or self._links_failsafe.any:
            status = M.MAV_STATE_CRITICAL  # a failsafe is active (commander's vehicle_status.failsafe)
        link.streams.heartbeat_sent(self._sim_s, now_wall)
        return [
            M.MAVLink_heartbeat_message(M.MAV_TYPE_FIXED_WING, M.MAV_AUTOPILOT_PX4, base, self._px4_mode, status, 3)
        ]

    def encode(self, msgid: int):
        if msgid == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            return M.MAVLink_autopilot_version_message(
                ap_telemetry.CAPABILITIES | M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE,
                facts.FIRMWARE_VERSION, 0, 0, 0, b"circumnv", b"\0" * 8, b"\0" * 8, 0, 0, self.system_id,
            )  # fmt: skip
        return super().encode(msgid)

    # --- setpoints --------------------------------------------------------------------------
    def offboard_setpoint(self, sender, type_mask: int, q, thrust: float) -> None:
        """A SET_ATTITUDE_TARGET, as handle_message_set_attitude_target reads it: proof of life
        in any mode unless the mask makes it nothing; flown only in OFFBOARD."""
        kind = offboard.setpoint_kind(type_mask)
        if kind == offboard.IGNORED:
            self.counters["setpoints_ignored_mask"] += 1
            return
        angles = euler_from_quaternion(q) if kind == offboard.ATTITUDE else None
        if kind == offboard.ATTITUDE and angles is None:
            self.counters["setpoints_invalid"] += 1  # ours: a non-unit q is no attitude
            return
        self.proof.seen(self._sim_s)
        if self._px4_mode != facts.OFFBOARD:
            self.counters["setpoints_outside_guided"] += 1
            return
        if kind == offboard.BODY_RATE:
            self.counters["setpoints_body_rate"] += 1  # not flown here: the last attitude holds
            return
        self._attitude = angles
        self._thrust = offboard.thrust_of(type_mask, thrust)
        self._fly_attitude()
        self.counters["setpoints_applied"] += 1
        if not self._setpoint_active:
            self._setpoint_active = True
            self.statustext(M.MAV_SEVERITY_INFO, "Offboard: attitude setpoints")

    def _thrust_model(self) -> offboard.ThrustModel:
        p = self.params
        return offboard.ThrustModel(
            p["FW_THR_TRIM"], p["FW_AIRSPD_MIN"], p["FW_AIRSPD_TRIM"], p["FW_AIRSPD_MAX"], p[facts.THRUST_SINK_PARAM]
        )

    def _fly_attitude(self) -> None:
        """Fly the last attitude setpoint: the roll clamped to FW_R_LIM (and the airframe), the
        pitch to FW_P_LIM_MIN/MAX less the sink of a thrust deficit, the thrust as airspeed."""
        if self._attitude is None:
            return
        roll, pitch = self._attitude
        left, right = self._bank_limits
        g = self._nav.guided
        g.force_roll(max(-left, min(right, roll)), self._sim_s)
        lo, hi = math.radians(self.params["FW_P_LIM_MIN"]), math.radians(self.params["FW_P_LIM_MAX"])
        model = self._thrust_model()
        g.force_pitch(model.flown_pitch(max(lo, min(hi, pitch)), self._thrust, self._state.airspeed_mps), self._sim_s)
        self.backend.command_bank(g.roll_rad)
        self.backend.command_airspeed(model.airspeed(self._thrust))

    # --- timeouts ---------------------------------------------------------------------------
    def _check_setpoint_timeout(self) -> None:
        """In OFFBOARD: the last setpoint is flown until the offboard signal is older than
        COM_OF_LOSS_T, then COM_OBL_RC_ACT's mode (failsafe.cpp ``checkModeFallback`` ->
        ``fromOffboardLossActParam``)."""
        if self._px4_mode != facts.OFFBOARD:
            return
        if self.proof.fresh(self._sim_s, self.params["COM_OF_LOSS_T"]):
            if self._attitude is not None and self._sim_s - self._nav.guided.roll_at_s > REFLY_S:
                self._fly_attitude()  # keep flying it (the shared navigator would loiter after 3 s)
            return
        action = int(self.params["COM_OBL_RC_ACT"])
        fallback = facts.OBL_FALLBACK[action]
        self.counters["offboard_losses"] += 1
        self.counters["setpoint_timeouts"] += 1
        self._setpoint_active = False
        self.enter_px4_mode(facts.MODES[fallback], "offboard_loss")
        self.statustext(M.MAV_SEVERITY_CRITICAL, f"Failsafe: offboard lost, {facts.OBL_WORDS[action]}")

    def hold_at(self, lat_deg: float, lon_deg: float, alt_m: float) -> None:
        """Hold (AUTO.LOITER) about ``(lat, lon)`` at ``alt_m`` AMSL (a NaN: where it is), as
        Loiter::on_activation flies a reposition (handlers.do_reposition), unless the geofence
        (GF_MAX_HOR_DIST / GF_MAX_VER_DIST about home) refuses the point."""
        s = self._state
        if not (math.isfinite(lat_deg) and math.isfinite(lon_deg)):
            lat_deg, lon_deg = s.lat_deg, s.lon_deg
        alt = alt_m if math.isfinite(alt_m) else s.alt_m
        east, north, up = self._home_frame.to_enu(lat_deg, lon_deg, alt)
        p = self.params
        if (p["GF_MAX_HOR_DIST"] > 0 and math.hypot(east, north) > p["GF_MAX_HOR_DIST"]) or (
            p["GF_MAX_VER_DIST"] > 0 and up > p["GF_MAX_VER_DIST"]
        ):
            self.statustext(M.MAV_SEVERITY_CRITICAL, "Reposition is outside geofence")
            return
        nav = self._nav
        nav.centre, nav.radius_m, nav.ccw = (lat_deg, lon_deg, alt), 0.0, False  # NAV_LOITER_RAD, clockwise
        nav.command_altitude(alt)
        nav.next_s = self._sim_s

    def _check_fence(self) -> None:
        """PX4's geofence (src/modules/navigator/geofence.cpp ``Geofence::isInsidePolygonOrCircle``
        and the max distance / height checks ``GF_MAX_HOR_DIST``/``GF_MAX_VER_DIST`` about home;
        navigator.cpp ``geofence_breach_check`` -> GF_ACTION): Return, Hold or a warning."""
        if self._sim_s < self._next_fence_s:
            return
        self._next_fence_s = self._sim_s + 0.1
        p = self.params
        s = self._state
        east, north, up = self._home_frame.to_enu(s.lat_deg, s.lon_deg, s.alt_m)
        too_far = p["GF_MAX_HOR_DIST"] > 0 and math.hypot(east, north) > p["GF_MAX_HOR_DIST"]
        too_high = p["GF_MAX_VER_DIST"] > 0 and up > p["GF_MAX_VER_DIST"]
        breached = too_far or too_high
        if breached == self._gf_breached:
            return
        self._gf_breached = breached
        if not breached:
            return
        self.counters["fence_breaches"] += 1
        action = int(p["GF_ACTION"])
        what = "max distance" if too_far else "max height"
        self.statustext(M.MAV_SEVERITY_CRITICAL, f"Geofence violated: {what}")
        if action == facts.GF_RTL:
            self.enter_px4_mode(facts.MODES["AUTO.RTL"], "fence")
        elif action == facts.GF_HOLD:
            self.enter_px4_mode(facts.MODES["AUTO.LOITER"], "fence")

    @property
    def failsafe(self) -> str:
        """PX4's link failsafes: "rc" or "gcs" while one's action is pending or taken, else "none"."""
        active = self._links_failsafe.active
        return active[0].cause if active else "none"

    def _check_failsafes(self) -> None:
        """NAV_RCL_ACT and NAV_DLL_ACT (:mod:`.failsafe`, failsafe.cpp ``checkStateAndMode``)."""
        severities = {"critical": M.MAV_SEVERITY_CRITICAL, "warning": M.MAV_SEVERITY_WARNING}
        f = self._links_failsafe
        for d in f.update(self._sim_s, self.params, self.mode_name, self._armed):
            self.statustext(severities.get(d.severity, M.MAV_SEVERITY_INFO), d.text)
            if d.mode is None:
                continue
            if d.reason == "failsafe":
                self.counters[f"failsafe_{d.cause}"] += 1
                self._setpoint_active = False
            self.enter_px4_mode(facts.MODES[d.mode], d.reason)

    def gcs_heartbeat(self, system: int) -> None:
        """Not used on PX4: a ground station is known by its HEARTBEAT type (:meth:`heartbeat_from`)."""

    def heartbeat_from(self, mav_type: int) -> None:
        """A HEARTBEAT of ``mav_type``: a MAV_TYPE_GCS one resets the data-link timer
        (mavlink_receiver.cpp ``handle_message_heartbeat`` -> ``heartbeat_type_gcs``)."""
        if mav_type == M.MAV_TYPE_GCS:
            self._links_failsafe.gcs_heartbeat(self._sim_s)

    def set_rc_link(self, ok: bool) -> None:
        """Emulate the RC receiver's link (a fault hook): lost -> PX4's NAV_RCL_ACT failsafe."""
        self._links_failsafe.rc(bool(ok), self._sim_s)

    def apply_param(self, name: str) -> None:
        """What a changed parameter does now."""
        if name == "FW_R_LIM":
            self.apply_bank_limits()
        elif name == "FW_AIRSPD_TRIM" and self._px4_mode != facts.OFFBOARD:
            self.backend.command_airspeed(self.params[name])
        elif name in ("RTL_RETURN_ALT", "NAV_LOITER_RAD") and self._px4_mode == facts.MODES["AUTO.RTL"]:
            self.start_mode(self._mode)
