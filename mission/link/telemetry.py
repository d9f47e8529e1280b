"""The vehicle's streams: HEARTBEAT, GLOBAL_POSITION_INT + ATTITUDE + VFR_HUD -> ``VehicleState``,
and STATUSTEXT. Everything here uses the vehicle's own time stamps; only the heartbeat's arrival
is taken on the wall clock (link loss is judged on it)."""

from __future__ import annotations

import collections
import math
import time
from typing import TYPE_CHECKING, Any

from mission.errors import LinkTimeout
from mission.link.base import VehicleState
from mission.link.frames import EnuFrame
from vehicles.limits import wrap
from vehicles.mavlink_profile import MODE_NAMES, mavlink

if TYPE_CHECKING:
    from mission.link.connection import MavlinkConnection

M = mavlink
STATUSTEXTS_KEPT = 100


def vehicle_state(
    pos, attitude, vfr, heartbeat, heartbeats: int, frame: EnuFrame, mode_names=MODE_NAMES
) -> VehicleState:
    """One ``VehicleState`` from a GLOBAL_POSITION_INT ``pos`` and the latest ATTITUDE, VFR_HUD and
    HEARTBEAT (each may be None: then heading from ``pos.hdg``, airspeed = groundspeed, mode
    "UNKNOWN"). ``heartbeats`` is how many heartbeats were heard when mode/armed are taken."""
    lat, lon, alt = pos.lat * 1e-7, pos.lon * 1e-7, pos.alt * 1e-3
    east, north, up = frame.to_enu(lat, lon, alt)
    vn, ve, vd = pos.vx * 0.01, pos.vy * 0.01, pos.vz * 0.01
    if attitude is not None:
        yaw, roll, pitch = attitude.yaw, attitude.roll, attitude.pitch
        cos_pitch = max(math.cos(pitch), 1e-3)
        psi_dot = (attitude.pitchspeed * math.sin(roll) + attitude.yawspeed * math.cos(roll)) / cos_pitch
    else:
        yaw, roll, psi_dot = math.radians(pos.hdg * 0.01), 0.0, 0.0
    gamma = float(wrap(math.pi / 2 - yaw))
    hb = heartbeat
    mode = mode_names.get(hb.custom_mode, f"MODE_{hb.custom_mode}") if hb is not None else "UNKNOWN"
    armed = bool(hb is not None and hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
    groundspeed = math.hypot(vn, ve)
    airspeed = vfr.airspeed if vfr is not None else groundspeed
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
        heartbeat_seq=heartbeats,
    )


class Telemetry:
    """The latest of each stream, taken in by ``io``'s reader under ``io.cond``, and the waits on them."""

    def __init__(self, io: MavlinkConnection, frame: EnuFrame):
        self._io = io
        self.frame = frame
        self.mode_names = MODE_NAMES  # custom_mode -> name: the autopilot's (set by the link's profile)
        self.heartbeat: Any = None  # the latest HEARTBEAT
        self.heartbeat_wall = -math.inf  # monotonic time it arrived
        self.heartbeats = 0  # heard so far
        self.samples = 0  # GLOBAL_POSITION_INT and ATTITUDE frames taken in
        self.attitude: Any = None
        self.vfr: Any = None
        self.state: VehicleState | None = None
        self.statustexts: collections.deque[str] = collections.deque(maxlen=STATUSTEXTS_KEPT)
        self.statustext_count = 0  # ever received (the deque keeps the last 100)
        # ATTITUDE / VFR_HUD frames refused for a non-finite float (their CRC passed): the last good
        # one stays in use, so a NaN never reaches the guidance's bank, course hold or airspeed.
        self.rejected = 0
        io.on("HEARTBEAT", self._on_heartbeat)
        io.on("GLOBAL_POSITION_INT", self._on_position)
        io.on("ATTITUDE", self._on_attitude)
        io.on("VFR_HUD", self._on_vfr)
        io.on("STATUSTEXT", self._on_statustext)

    # --- handlers (under io.cond) ----------------------------------------------------------
    def _on_heartbeat(self, msg) -> None:
        self.heartbeat = msg
        self.heartbeat_wall = time.monotonic()
        self.heartbeats += 1

    def _on_position(self, msg) -> None:
        self.samples += 1
        self.state = vehicle_state(
            msg, self.attitude, self.vfr, self.heartbeat, self.heartbeats, self.frame, self.mode_names
        )

    def _on_attitude(self, msg) -> None:
        self.samples += 1
        if not all(map(math.isfinite, (msg.roll, msg.pitch, msg.yaw, msg.rollspeed, msg.pitchspeed, msg.yawspeed))):
            self.rejected += 1
            return
        self.attitude = msg

    def _on_vfr(self, msg) -> None:
        if not (math.isfinite(msg.airspeed) and msg.airspeed >= 0.0):
            self.rejected += 1
            return
        self.vfr = msg

    def _on_statustext(self, msg) -> None:
        text = msg.text if isinstance(msg.text, str) else msg.text.decode("ascii", "replace")
        self.statustexts.append(text.split("\0", 1)[0])
        self.statustext_count += 1

    # --- waits -----------------------------------------------------------------------------
    def wait_state(self, newer_than_s: float | None = None, timeout_s: float = 1.0) -> VehicleState:
        """Block until a state stamped later than ``newer_than_s`` (vehicle time) arrives."""
        io = self._io
        ok = io.wait_for(
            lambda: self.state is not None and (newer_than_s is None or self.state.time_s > newer_than_s) or io.closed,
            timeout_s,
        )
        state = self.state
        if not ok or state is None:
            io.check()
            raise LinkTimeout(f"system {io.system_id}: no telemetry newer than {newer_than_s} within {timeout_s:g} s")
        return state

    def wait_statustext(self, contains: str, timeout_s: float = 5.0) -> str:
        """Wait for a STATUSTEXT containing ``contains`` (seen since the link opened)."""
        found = self._io.wait_for(lambda: next(((t,) for t in self.statustexts if contains in t), None), timeout_s)
        if not found:
            raise LinkTimeout(f"system {self._io.system_id}: no STATUSTEXT with {contains!r} within {timeout_s:g} s")
        return found[0]

    def statustexts_since(self, count: int) -> tuple[list[str], int]:
        """STATUSTEXTs received after the first ``count`` (at most the last 100), and the new count."""
        with self._io.cond:
            total = self.statustext_count
            new = min(total - count, len(self.statustexts))
            return (list(self.statustexts)[-new:] if new > 0 else []), total

    def wait_heartbeat(self, predicate=lambda hb: True, timeout_s: float = 3.0):
        """Wait for a heartbeat (newer than now) satisfying ``predicate``."""
        with self._io.cond:
            start = self.heartbeats
        found = self._io.wait_for(
            lambda: self.heartbeats > start and predicate(self.heartbeat) and (self.heartbeat,), timeout_s
        )
        if not found:
            raise LinkTimeout(f"system {self._io.system_id}: no matching heartbeat within {timeout_s:g} s")
        return found[0]
