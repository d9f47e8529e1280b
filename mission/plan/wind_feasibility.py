"""Can an aircraft hold its orbit on one side in the design wind? (docs/guides/wind.md)

One answer per (aircraft, orbit direction), used twice: the plan's "auto" orbit direction takes a
direction every aircraft of the leader's tree can hold in the design wind, and `mission check`
prints the same numbers (and refuses, naming the side and the radius needed, when neither
direction works). Pure: numbers in, a verdict out.

- ground mode (the ground-frame law): the still-air turn limits hold unchanged on the ground
  track (the plan's Theorem 3 ranking covers them), plus the ground-speed hold: airspeed
  ``v -+ w`` inside ``airspeed_range``, and the airspeed rate it asks for on the orbit,
  ``V_g |omega| max sin(crab) = |omega| w`` (the crab's sine peaks at ``w / v``), within the
  hold's rate limit. Neither depends on the side, so wind never flips a ground-mode direction;
- air mode (the paper's law on air data): downwind the ground speed is ``V + w``, so the tightest
  ground circle the side's bank allows is ``R_min = (V + w)^2 / (g tan bank_side)``. An aircraft
  with asymmetric bank limits (a damaged aileron) can need the other direction.
"""

import math
from dataclasses import dataclass

from mission.guidance.wind import AIRSPEED_RATE_MAX
from mission.scenario.model import VehicleSpec
from vehicles.limits import G_MPS2


@dataclass(frozen=True)
class WindSide:
    vehicle: int
    direction: int  # +1 CCW (turns left), -1 CW (turns right)
    ok: bool
    why: str  # what fails, or what holds, in one clause
    data: dict

    @property
    def side(self) -> str:
        return "left" if self.direction > 0 else "right"


def wind_side(spec: VehicleSpec, direction: int, omega_abs: float, wind_mps: float, mode: str) -> WindSide:
    """``spec`` orbiting at ``omega_abs`` rad/s (radius ``v / omega_abs``) in ``direction``."""
    v = spec.speed_mps
    radius = v / omega_abs
    side = "left" if direction > 0 else "right"
    if mode == "air":
        bank = spec.bank_limits_deg[0 if direction > 0 else 1]
        r_min = (v + wind_mps) ** 2 / (G_MPS2 * math.tan(math.radians(bank)))
        data = {"r_min": r_min, "radius": radius, "side": side, "bank_deg": bank, "wind": wind_mps}
        if r_min > radius:
            why = f"needs a radius of at least {r_min:.0f} m on its {side} side ({bank:g} deg bank) in air mode"
            return WindSide(spec.id, direction, False, why, data)
        return WindSide(spec.id, direction, True, f"smallest air-mode orbit {r_min:.0f} m", data)
    lo, hi = spec.airspeed_bounds
    rate = omega_abs * wind_mps
    data = {"airspeed_needed": [v - wind_mps, v + wind_mps], "airspeed_range": [lo, hi], "wind": wind_mps}
    if v - wind_mps <= 0 or lo > v - wind_mps + 1e-9 or hi < v + wind_mps - 1e-9:
        why = (
            f"the ground-speed hold needs airspeed {max(v - wind_mps, 0):.1f}..{v + wind_mps:.1f} m/s, "
            f"airspeed_range is [{lo:g}, {hi:g}]"
        )
        return WindSide(spec.id, direction, False, why, data)
    data["airspeed_rate"] = rate
    if rate > AIRSPEED_RATE_MAX:
        why = f"the hold would ask {rate:.2f} m/s^2 of airspeed change, more than {AIRSPEED_RATE_MAX:g}"
        return WindSide(spec.id, direction, False, why, data)
    why = f"airspeed {v - wind_mps:.1f}..{v + wind_mps:.1f} m/s within [{lo:g}, {hi:g}], at most {rate:.2f} m/s^2"
    return WindSide(spec.id, direction, True, why, data)


def tree_wind_sides(specs, direction: int, omega_abs: float, wind_mps: float, mode: str) -> list[WindSide]:
    """Every aircraft of one leader's tree (``specs``: the leader and the followers rooted at it,
    all flying the leader's rate) in ``direction``."""
    return [wind_side(s, direction, omega_abs, wind_mps, mode) for s in specs]


def design_wind(scenario) -> float:
    """The design wind speed (m/s), 0 without ``[wind]``."""
    return scenario.wind.design_speed_mps if scenario.wind is not None else 0.0
