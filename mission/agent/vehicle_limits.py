"""The agent knows its vehicle (docs/guides/safety.md): steer within the tighter of the scenario's bank limits
and the vehicle's own, and refuse a flight those limits cannot hold. Pure: no I/O.

Degrees for bank limits (both positive; left, right), rad/s for turn rates (+ left), as in the
scenario model.
"""

from __future__ import annotations

from dataclasses import dataclass

from mission.errors import InfeasibleError
from vehicles.limits import turn_rate_limits_from_bank


@dataclass(frozen=True)
class SteeringLimits:
    bank_deg: tuple[float, float]  # (left, right) the agent steers within
    turn_rate: tuple[float, float]  # (u_min < 0, u_max > 0) rad/s at the scenario speed
    warning: str | None  # one line when the vehicle's limits differ from the scenario's


def steering_limits(
    aircraft_id: int,
    scenario_bank_deg: tuple[float, float],
    vehicle_bank_deg: tuple[float, float] | None,
    speed_mps: float,
    source: str = "the vehicle's parameters",
) -> SteeringLimits:
    """Per side, the smaller of the scenario's and the vehicle's bank limit (the vehicle's None =
    it has none we can read: the scenario's stand, with a warning)."""
    s_left, s_right = scenario_bank_deg
    warning: str | None
    if vehicle_bank_deg is None:
        u = turn_rate_limits_from_bank(s_left, s_right, speed_mps)
        warning = (
            f"aircraft {aircraft_id}: the vehicle reports no bank-limit parameter; steering within the "
            f"scenario's {s_left:g}°/{s_right:g}° (left/right)"
        )
        return SteeringLimits((s_left, s_right), (float(u[0]), float(u[1])), warning)
    v_left, v_right = vehicle_bank_deg
    left, right = min(s_left, v_left), min(s_right, v_right)
    u_min, u_max = (float(x) for x in turn_rate_limits_from_bank(left, right, speed_mps))
    warning = None
    if (v_left, v_right) != (s_left, s_right):
        warning = (
            f"aircraft {aircraft_id}: vehicle bank limits {v_left:g}°/{v_right:g}° ({source}) differ from the "
            f"scenario's {s_left:g}°/{s_right:g}° (left/right): steering within {left:g}°/{right:g}° "
            f"(turn rate [{u_min:+.3f}, {u_max:+.3f}] rad/s)"
        )
    return SteeringLimits((left, right), (u_min, u_max), warning)


def require_holdable(aircraft_id: int, limits: SteeringLimits, omega_root: float | None) -> None:
    """Refuse when the tightened limits cannot hold the swarm's turn rate (Theorem 3: the orbit
    needs u_min < omega < u_max; at the limit the aircraft would circle wider than planned)."""
    if omega_root is None:
        return
    u_min, u_max = limits.turn_rate
    if not u_min < omega_root < u_max:
        left, right = limits.bank_deg
        raise InfeasibleError(
            f"aircraft {aircraft_id}: within bank limits {left:g}°/{right:g}° (left/right) the turn rate is "
            f"[{u_min:+.3f}, {u_max:+.3f}] rad/s, which cannot hold the swarm's orbit turn rate {omega_root:+.3f} "
            "rad/s; refusing to fly (widen the vehicle's ROLL_LIMIT_DEG / CN_ROLL_* or change the scenario)"
        )
