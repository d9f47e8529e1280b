"""The backend's own autopilot: wires the lateral and longitudinal loops into one pure step.

Per-tick values (state, sensors, targets, surfaces) are frozen msgspec Structs rather than
dataclasses: they are built 24 times per simulated second and a frozen dataclass costs ~10x
more to construct, which alone took the loops below 0.8 of bare JSBSim speed.

``autopilot_step(state, sensors, targets, limits, gains, dt) -> (state, surfaces)``: state in,
state out, so the same code serves the backend, the tests and offline tuning.
"""

from dataclasses import dataclass, field

import msgspec

from vehicles.kinematics import bank_for_yaw_rate

from .lateral import BankLimits, LateralGains, LateralState, lateral_step
from .longitudinal import LongitudinalGains, LongitudinalState, longitudinal_step


class Sensors(msgspec.Struct, frozen=True, gc=False):
    """What the loops read each tick (SI, radians, MAVLink body-axis signs)."""

    phi_rad: float
    theta_rad: float
    p_radps: float
    q_radps: float
    beta_rad: float
    psidot_radps: float  # Euler heading rate, + clockwise
    tas_mps: float
    alt_m: float
    climb_mps: float


class Targets(msgspec.Struct, frozen=True, gc=False):
    """What the endpoint asked for. Exactly one of ``bank_rad`` / ``yaw_rate_radps`` is used:
    ``yaw_rate_radps`` when it is not None."""

    bank_rad: float = 0.0
    yaw_rate_radps: float | None = None
    alt_m: float = 0.0
    tas_mps: float = 30.0


@dataclass(frozen=True)
class Gains:
    lateral: LateralGains = field(default_factory=LateralGains)
    longitudinal: LongitudinalGains = field(default_factory=LongitudinalGains)


class AutopilotState(msgspec.Struct, frozen=True, gc=False):
    lateral: LateralState = msgspec.field(default_factory=LateralState)
    longitudinal: LongitudinalState = msgspec.field(default_factory=LongitudinalState)


class Surfaces(msgspec.Struct, frozen=True, gc=False):
    """Normalised JSBSim commands: aileron, elevator, rudder in [-1, 1], throttle in [0, 1]."""

    aileron: float
    elevator: float
    rudder: float
    throttle: float


def bank_command(t: Targets, tas_mps: float, limits: BankLimits) -> float:
    """The bank the lateral loop should hold (rad, + right), clipped to the physical limits."""
    if t.yaw_rate_radps is not None:
        return limits.clip(bank_for_yaw_rate(t.yaw_rate_radps, tas_mps))
    return limits.clip(t.bank_rad)


def autopilot_step(
    s: AutopilotState, m: Sensors, t: Targets, limits: BankLimits, g: Gains, dt_s: float
) -> tuple[AutopilotState, Surfaces]:
    """One control tick of ``dt_s`` seconds."""
    lat, aileron, rudder = lateral_step(
        s.lateral,
        bank_command(t, m.tas_mps, limits),
        limits,
        m.phi_rad,
        m.p_radps,
        m.beta_rad,
        m.psidot_radps,
        m.tas_mps,
        g.lateral,
        dt_s,
    )
    lon, elevator, throttle = longitudinal_step(
        s.longitudinal,
        t.alt_m,
        t.tas_mps,
        m.alt_m,
        m.climb_mps,
        m.theta_rad,
        m.q_radps,
        m.tas_mps,
        m.phi_rad,
        g.longitudinal,
        dt_s,
    )
    return AutopilotState(lat, lon), Surfaces(aileron, elevator, rudder, throttle)
