"""The vehicle's own safety decisions, pure: the geofence test and the failsafe ladder.

Geofence (ArduPilot AC_Fence, FENCE_TYPE bits 1 max altitude, 2 circle about home, 8 min
altitude): :func:`fence_breach` says which limit a position breaks. Failsafe ladder (ArduPlane):
no setpoint for 3 s in GUIDED -> loiter where it is (short); FS_LONG_TIMEOUT s more of that ->
FS_LONG_ACTN (0 keep loitering, 1 RTL, 2 glide = FBWA). The endpoint acts on the results.
"""

from dataclasses import dataclass

from vehicles.mavlink_profile import mavlink as M

from .params import FENCE_ALT_MAX_BIT, FENCE_ALT_MIN_BIT, FENCE_CIRCLE_BIT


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


@dataclass
class FailsafeLadder:
    """Where the vehicle is on the ladder: 0 steered (or never steered), 1 loitering after the
    setpoint timeout (since ``short_at_s``), 2 long action taken."""

    stage: int = 0
    short_at_s: float = 0.0

    def steered(self) -> None:
        self.stage = 0

    def short(self, sim_s: float) -> None:
        self.stage, self.short_at_s = 1, sim_s

    def long_due(self, sim_s: float, timeout_s: float) -> bool:
        """True once, when the short failsafe has lasted ``timeout_s``; the stage moves to 2."""
        if self.stage == 1 and sim_s - self.short_at_s >= timeout_s:
            self.stage = 2
            return True
        return False
