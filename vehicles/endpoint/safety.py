"""The vehicle's own safety decisions, pure: the geofence test and ArduPlane's RC and GCS failsafes.

Geofence (libraries/AC_Fence, FENCE_TYPE bits 1 max altitude, 2 circle about home, 8 min
altitude; a polygon, bit 4, cannot be loaded here so it never breaches): :func:`fence_breach`
says which limit a position breaks.

Failsafes (:class:`Failsafes`), as ArduPlane has them. They are triggered by a lost RC link or
by lost heartbeats of the ground station, never by lost setpoints (ArduPlane/mode_guided.cpp:
a GUIDED aircraft without attitude targets simply flies to its GUIDED target and loiters there):

- short (RC only): RC lost for FS_SHORT_TIMEOUT with THR_FAILSAFE on -> FS_SHORT_ACTN
  (ArduPlane/radio.cpp ``Plane::control_failsafe``, events.cpp ``rc_failsafe_short_on_event``);
- long: RC lost for FS_LONG_TIMEOUT (counted from the short failsafe's start), or with
  FS_GCS_ENABL no HEARTBEAT from system SYSID_MYGCS for FS_LONG_TIMEOUT -> FS_LONG_ACTN
  (ArduPlane/system.cpp ``Plane::check_long_failsafe``, events.cpp ``failsafe_long_on_event``).
  The GCS timer starts at boot (system.cpp ``init_ardupilot`` calls ``sysid_mygcs_seen``) and
  only heartbeats from SYSID_MYGCS reset it (GCS_Common.cpp ``GCS_MAVLINK::handle_heartbeat``):
  a companion computer's heartbeats, with the vehicle's own system id, do not.

The endpoint acts on the :class:`Event` results.
"""

from dataclasses import dataclass

from vehicles.arduplane import (
    AUTO,
    FENCE_ALT_MAX_BIT,
    FENCE_ALT_MIN_BIT,
    FENCE_CIRCLE_BIT,
    FS_GCS_HB_AUTO,
    FS_GCS_OFF,
    FS_SHORT_DISABLED,
)
from vehicles.mavlink_profile import mavlink as M

NONE, SHORT, LONG, GCS = "none", "short", "long", "gcs"  # ArduPlane's failsafe.state values


@dataclass(frozen=True)
class Breach:
    type: int  # FENCE_BREACH_*
    text: str  # for the STATUSTEXT


def fence_breach(east_m: float, north_m: float, up_m: float, params) -> Breach | None:
    """The limit (east, north, up about home, metres) breaks with the fence as ``params`` set
    it, or None (inside, or the fence is off). Altitude limits are tested first (ArduPilot order)."""
    if params["FENCE_ENABLE"] != 1:
        return None
    kinds = int(params["FENCE_TYPE"])
    if kinds & FENCE_ALT_MAX_BIT and up_m > params["FENCE_ALT_MAX"]:
        return Breach(M.FENCE_BREACH_MAXALT, f"Fence breach: altitude {up_m:.0f} m > {params['FENCE_ALT_MAX']:g} m")
    if kinds & FENCE_ALT_MIN_BIT and up_m < params["FENCE_ALT_MIN"]:
        return Breach(M.FENCE_BREACH_MINALT, f"Fence breach: altitude {up_m:.0f} m < {params['FENCE_ALT_MIN']:g} m")
    distance = (east_m * east_m + north_m * north_m) ** 0.5
    if kinds & FENCE_CIRCLE_BIT and distance > params["FENCE_RADIUS"]:
        return Breach(
            M.FENCE_BREACH_BOUNDARY, f"Fence breach: {distance:.0f} m from home > {params['FENCE_RADIUS']:g} m"
        )
    return None


@dataclass(frozen=True)
class Event:
    """A failsafe change: ``kind`` "short_on", "long_on", "short_off" or "long_off"; ``cause``
    "RC" or "GCS" (the STATUSTEXT names it as ArduPlane does)."""

    kind: str
    cause: str


@dataclass
class Failsafes:
    """ArduPlane's failsafe state machine on simulated seconds. Feed it with :meth:`rc` (the RC
    link's health), :meth:`gcs_heartbeat` (a HEARTBEAT from SYSID_MYGCS) and call
    :meth:`update` after each physics step."""

    state: str = NONE
    rc_ok: bool = True
    last_valid_rc_s: float = 0.0
    short_since_s: float = 0.0
    gcs_seen_s: float = 0.0  # boot counts as seen (system.cpp init_ardupilot)

    @property
    def any(self) -> bool:
        """True while a failsafe is on (HEARTBEAT system_status CRITICAL, GCS_MAVLink_Plane.cpp
        ``vehicle_system_status``)."""
        return self.state != NONE

    def rc(self, ok: bool, now_s: float) -> None:
        if ok:
            self.last_valid_rc_s = now_s
        self.rc_ok = ok

    def gcs_heartbeat(self, now_s: float) -> None:
        self.gcs_seen_s = now_s

    def update(self, now_s: float, params, mode: int) -> list[Event]:
        """What changes now, in order. ``params`` gives THR_FAILSAFE, FS_SHORT_*, FS_LONG_TIMEOUT
        and FS_GCS_ENABL."""
        if self.rc_ok:
            self.last_valid_rc_s = now_s
        events: list[Event] = []
        rc_lost = not self.rc_ok and params["THR_FAILSAFE"] == 1
        # Short: ArduPlane/radio.cpp control_failsafe -> events.cpp rc_failsafe_short_on_event.
        if self.state == NONE and rc_lost and int(params["FS_SHORT_ACTN"]) != FS_SHORT_DISABLED:
            if now_s - self.last_valid_rc_s >= params["FS_SHORT_TIMEOUT"]:
                self.state, self.short_since_s = SHORT, now_s
                events.append(Event("short_on", "RC"))
        elif self.state == SHORT and not rc_lost:
            self.state = NONE
            events.append(Event("short_off", "RC"))
        # Long: ArduPlane/system.cpp check_long_failsafe.
        timeout = params["FS_LONG_TIMEOUT"]
        gcs_mode = int(params["FS_GCS_ENABL"])
        gcs_lost = gcs_mode != FS_GCS_OFF and (gcs_mode != FS_GCS_HB_AUTO or mode == AUTO)
        gcs_lost = gcs_lost and now_s - self.gcs_seen_s > timeout
        if self.state not in (LONG, GCS):
            rc_since = self.short_since_s if self.state == SHORT else self.last_valid_rc_s
            if rc_lost and now_s - rc_since > timeout:
                self.state = LONG
                events.append(Event("long_on", "RC"))
            elif gcs_lost:
                self.state = GCS
                events.append(Event("long_on", "GCS"))
        elif self.state == LONG and not rc_lost:
            self.state = NONE
            events.append(Event("long_off", "RC"))
        elif self.state == GCS and not gcs_lost:
            self.state = NONE
            events.append(Event("long_off", "GCS"))
        return events
