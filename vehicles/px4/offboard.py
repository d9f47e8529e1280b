"""PX4's offboard rules, pure: what a SET_ATTITUDE_TARGET is to PX4, the proof of life that
OFFBOARD needs, and our thrust model of attitude flight.

Sources (``PX4/PX4-Autopilot``):
- ``src/modules/mavlink/mavlink_receiver.cpp`` ``MavlinkReceiver::handle_message_set_attitude_target``:
  the attitude is used unless ATTITUDE_IGNORE is set; otherwise it is a body-rate setpoint only
  when both the roll- and pitch-rate bits are clear; anything else is dropped. Either kind
  publishes ``offboard_control_mode`` (the proof of life) in every mode; the setpoint itself is
  flown only in OFFBOARD. THROTTLE_IGNORE leaves the thrust at zero (``fill_thrust`` is not called).
- ``src/modules/commander/HealthAndArmingChecks/checks/offboardCheck.cpp``
  ``OffboardChecks::checkAndReport``: offboard is available while the last
  ``offboard_control_mode`` is younger than COM_OF_LOSS_T.
"""

import math
from dataclasses import dataclass

from vehicles.mavlink_profile import (
    ATT_IGNORE_ATTITUDE,
    ATT_IGNORE_PITCH_RATE,
    ATT_IGNORE_ROLL_RATE,
    ATT_IGNORE_THROTTLE,
)

ATTITUDE, BODY_RATE, IGNORED = "attitude", "body_rate", "ignored"


def setpoint_kind(type_mask: int) -> str:
    """What PX4 makes of a SET_ATTITUDE_TARGET ``type_mask``: "attitude" (q used), "body_rate"
    (attitude ignored, roll and pitch rates used) or "ignored" (no setpoint, no proof of life:
    ArduPlane's roll-only 198 and the yaw-rate-only 195 are both this)."""
    if not type_mask & ATT_IGNORE_ATTITUDE:
        return ATTITUDE
    if not type_mask & (ATT_IGNORE_ROLL_RATE | ATT_IGNORE_PITCH_RATE):
        return BODY_RATE
    return IGNORED


def thrust_of(type_mask: int, thrust: float) -> float:
    """The thrust PX4 flies: the message's (clipped to 0..1) unless THROTTLE_IGNORE, then 0."""
    if type_mask & ATT_IGNORE_THROTTLE or not math.isfinite(thrust):
        return 0.0
    return max(0.0, min(1.0, float(thrust)))


@dataclass(frozen=True)
class ThrustModel:
    """Ours (PX4 flies a real airframe): trim thrust holds trim airspeed level; less thrust slows
    towards ``v_min`` and sinks, up to ``sink_max`` at zero thrust; more speeds up towards ``v_max``."""

    thr_trim: float
    v_min: float
    v_trim: float
    v_max: float
    sink_max: float

    def airspeed(self, thrust: float) -> float:
        if thrust >= self.thr_trim:
            span = max(1.0 - self.thr_trim, 1e-6)
            return self.v_trim + (thrust - self.thr_trim) / span * (self.v_max - self.v_trim)
        return self.v_trim - (self.thr_trim - thrust) / max(self.thr_trim, 1e-6) * (self.v_trim - self.v_min)

    def sink_mps(self, thrust: float) -> float:
        if thrust >= self.thr_trim:
            return 0.0
        return self.sink_max * (self.thr_trim - thrust) / max(self.thr_trim, 1e-6)

    def flown_pitch(self, pitch_rad: float, thrust: float, airspeed_mps: float) -> float:
        """The flight-path angle flown: the commanded pitch less the sink a thrust deficit costs."""
        sink = self.sink_mps(thrust) / max(airspeed_mps, 1.0)
        return pitch_rad - math.asin(min(1.0, sink))


class ProofOfLife:
    """When the last ``offboard_control_mode`` was published (simulated seconds)."""

    def __init__(self):
        self.last_s = -math.inf
        self.count = 0

    def seen(self, now_s: float) -> None:
        self.last_s = now_s
        self.count += 1

    def fresh(self, now_s: float, loss_timeout_s: float) -> bool:
        """offboardCheck.cpp: ``now < timestamp + COM_OF_LOSS_T``."""
        return now_s < self.last_s + loss_timeout_s
