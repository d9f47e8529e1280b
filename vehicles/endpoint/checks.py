"""The endpoint's periodic safety checks, ArduPlane's way: the geofence and the RC/GCS
failsafes (the decisions are the pure functions of :mod:`.safety` and :mod:`vehicles.arduplane`;
this mixin acts on them). Mixed into :class:`vehicles.endpoint.core.VehicleEndpoint`.
"""

import math
from typing import TYPE_CHECKING, Any

from vehicles.arduplane import FENCE_ACTIONS, FENCE_RTL, long_failsafe_mode, short_failsafe_mode
from vehicles.mavlink_profile import MODE_NAMES
from vehicles.mavlink_profile import mavlink as M

from . import modes, telemetry
from .safety import fence_breach

FENCE_PERIOD_S = 0.1  # geofence test rate (simulated seconds)
FENCE_ALT_MARGIN_M = 10.0  # an altitude breach with RTL_ALTITUDE -1 returns this far inside


class SafetyChecks:
    """Fence and failsafes; expects the endpoint's ``params``, ``_failsafes``, ``_nav`` and mode."""

    _next_fence_s: float  # when the fence is tested next (simulated s)

    if TYPE_CHECKING:  # a mixin: the attributes are VehicleEndpoint's (vehicles.endpoint.core)

        def __getattr__(self, name: str) -> Any: ...

    def relative_altitude_ok(self, up_m: float) -> bool:
        """A commanded altitude (m above home) is sane: finite, above the ground and below
        10 km, and inside the fence's altitudes while those are enforced (ours: ArduPlane takes
        any GUIDED_CHANGE_ALTITUDE but 0 and -1 and lets the fence act afterwards)."""
        if not (math.isfinite(up_m) and 0.0 < up_m <= 10_000.0):
            return False
        p = self.params
        if p["FENCE_ENABLE"] == 1:
            kinds = int(p["FENCE_TYPE"])
            if kinds & 1 and up_m >= p["FENCE_ALT_MAX"] or kinds & 8 and up_m <= p["FENCE_ALT_MIN"]:
                return False
        return True

    def destination_in_fence(self, lat_deg: float, lon_deg: float, alt_m: float) -> bool:
        """AC_Fence ``check_destination_within_fence`` (used by DO_REPOSITION): no enabled limit is
        broken at the destination."""
        east, north, up = self._home_frame.to_enu(lat_deg, lon_deg, alt_m)
        return fence_breach(east, north, up, self.params) is None

    def _rtl_altitude(self, breach_type: int | None = None) -> None:
        """RTL's altitude: RTL_ALTITUDE above home, or (-1) the present one, moved inside the fence
        when an altitude limit is what sent it home."""
        p = self.params
        if p["RTL_ALTITUDE"] >= 0:
            self._nav.command_altitude(self.home[2] + p["RTL_ALTITUDE"])
        elif breach_type == M.FENCE_BREACH_MAXALT:
            self._nav.command_altitude(self.home[2] + p["FENCE_ALT_MAX"] - FENCE_ALT_MARGIN_M)
        elif breach_type == M.FENCE_BREACH_MINALT:
            self._nav.command_altitude(self.home[2] + p["FENCE_ALT_MIN"] + FENCE_ALT_MARGIN_M)
        else:
            self._nav.command_altitude(self._state.alt_m)

    def _check_failsafes(self) -> None:
        """ArduPlane's RC and GCS failsafes (safety.Failsafes) and what each event does
        (ArduPlane/events.cpp: ``rc_failsafe_short_on_event``, ``failsafe_long_on_event``,
        ``rc_failsafe_short_off_event``, ``failsafe_long_off_event``, with their STATUSTEXTs)."""
        for event in self._failsafes.update(self._sim_s, self.params, self._mode):
            if event.kind == "short_on":
                self.counters["failsafe_short"] += 1
                self._saved_mode = self._mode
                new = short_failsafe_mode(self._mode, int(self.params["FS_SHORT_ACTN"]))
                if new is not None:
                    self.enter_mode(new, "rc_failsafe")
                    self.statustext(M.MAV_SEVERITY_WARNING, f"RC Short Failsafe: switched to {MODE_NAMES[new]}")
                else:
                    self.statustext(M.MAV_SEVERITY_WARNING, "RC Short Failsafe On")
            elif event.kind == "long_on":
                self.counters["failsafe_gcs" if event.cause == "GCS" else "failsafe_long"] += 1
                new = long_failsafe_mode(self._mode, int(self.params["FS_LONG_ACTN"]))
                if new is not None:
                    self.enter_mode(new, "gcs_failsafe" if event.cause == "GCS" else "rc_failsafe")
                cause = "GCS" if event.cause == "GCS" else "RC Long"
                self.statustext(M.MAV_SEVERITY_WARNING, f"{cause} Failsafe On: switched to {self.mode_name}")
            elif event.kind == "short_off":
                self.statustext(M.MAV_SEVERITY_WARNING, "RC Short Failsafe Cleared")
                if self._mode_reason == "rc_failsafe":  # restore the entry mode
                    self.enter_mode(self._saved_mode, "rc_failsafe_recovery")
                    self.statustext(M.MAV_SEVERITY_INFO, f"Flight mode {self.mode_name} restored")
            else:
                cause = "GCS" if event.cause == "GCS" else "RC Long"
                self.statustext(M.MAV_SEVERITY_WARNING, f"{cause} Failsafe Cleared")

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
        if action == FENCE_RTL:
            if self._mode != modes.RTL:
                self.enter_mode(modes.RTL, "fence")
            self._rtl_altitude(breach.type)
