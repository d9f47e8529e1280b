"""Can an aircraft hold its orbit on one side in the design wind? (docs/guides/wind.md)

One answer per (aircraft, orbit direction), used twice: the plan's "auto" orbit direction takes a
direction every aircraft of the leader's tree can hold in the design wind, and `mission check`
prints the same numbers (and refuses, naming the side and the radius needed, when neither
direction works). Pure: numbers in, a verdict out.

- ground mode (the ground-frame law): the still-air turn limits hold unchanged on the ground
  track (the plan's Theorem 3 ranking covers them), plus the ground-speed hold: airspeed
  ``v -+ w`` inside ``airspeed_range``, and the airspeed rate it asks for on the orbit,
  ``V_g |omega| max sin(crab) = |omega| w`` (the crab's sine peaks at ``w / v``), within the
  hold's rate limit. Neither depends on the side, so wind never flips a ground-mode direction.
  With ``[wind] turbulence``, the range must also leave room for the gusts: the longitudinal gust
  ``u`` (MIL-F-8785C sigma_u at the aircraft's altitude, :func:`vehicles.turbulence.dryden_parameters`)
  changes the airspeed one for one, so the hold must command ``v -+ w -+ u`` to keep its ground
  speed. Headroom beyond ``v -+ w`` of less than :data:`GUST_WARN_SIGMAS` sigma_u warns, of less
  than :data:`GUST_FAIL_SIGMAS` refuses (why those two: at the constants);
- air mode (the paper's law on air data): downwind the ground speed is ``V + w``, so the tightest
  ground circle the side's bank allows is ``R_min = (V + w)^2 / (g tan bank_side)``. An aircraft
  with asymmetric bank limits (a damaged aileron) can need the other direction.
"""

import math
from dataclasses import dataclass

from mission.guidance.wind import AIRSPEED_RATE_MAX
from mission.scenario.model import VehicleSpec
from vehicles.limits import G_MPS2
from vehicles.turbulence import dryden_parameters

# The gust headroom, in sigma_u, beyond the steady v -+ w. The gust is Gaussian, so on the leg
# where the steady need sits nearest a bound the hold is pinned there a fraction P(u > k sigma) of
# the time: 2.3 % at k = 2 (a warning: the ground speed gives now and then), 16 % at k = 1 (a
# refusal: a sixth of that leg, falling behind its neighbour all along it; the benchmark's case at
# 0.66 sigma flies 14.2 % of its radius at worst, only just inside the 15 % turbulence target with
# the path kept on the bound, 17.5 % without: docs/guides/wind.md#benchmark).
GUST_WARN_SIGMAS = 2.0
GUST_FAIL_SIGMAS = 1.0


@dataclass(frozen=True)
class WindSide:
    vehicle: int
    direction: int  # +1 CCW (turns left), -1 CW (turns right)
    ok: bool
    why: str  # what fails, or what holds, in one clause
    data: dict
    warn: bool = False  # holds, but with less gust headroom than GUST_WARN_SIGMAS

    @property
    def side(self) -> str:
        return "left" if self.direction > 0 else "right"


def wind_side(
    spec: VehicleSpec, direction: int, omega_abs: float, wind_mps: float, mode: str, turbulence: str = "none"
) -> WindSide:
    """``spec`` orbiting at ``omega_abs`` rad/s (radius ``v / omega_abs``) in ``direction``;
    ``turbulence``: the ``[wind]`` level, for the ground-speed hold's gust headroom."""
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
    if turbulence == "none":
        return WindSide(spec.id, direction, True, why, data)
    return _gust_margin(spec, direction, wind_mps, turbulence, why, data)


def _gust_margin(spec: VehicleSpec, direction: int, w: float, level: str, steady_why: str, data: dict) -> WindSide:
    """The steady need holds; does the range leave the gusts their headroom too?"""
    v, (lo, hi) = spec.speed_mps, spec.airspeed_bounds
    sigma = dryden_parameters(level, spec.altitude_m)[0]
    headroom = min(v - w - lo, hi - (v + w))
    k = headroom / sigma
    extra = GUST_WARN_SIGMAS * sigma
    need = [max(v - w - extra, 0.0), v + w + extra]
    data = data | {"turbulence": level, "gust_sigma": sigma, "gust_headroom": headroom, "gust_sigmas": k,
                   "airspeed_needed_gusts": need}  # fmt: skip
    gust = (
        f"in {level} turbulence (sigma_u {sigma:.2f} m/s at {spec.altitude_m:g} m) the hold needs airspeed "
        f"{need[0]:.1f}..{need[1]:.1f} m/s for {GUST_WARN_SIGMAS:g} sigma of gust headroom, airspeed_range is "
        f"[{lo:g}, {hi:g}]: {headroom:.1f} m/s beyond {v - w:.1f}..{v + w:.1f} m/s = {k:.2f} sigma"
    )
    if k < GUST_FAIL_SIGMAS:
        pinned = f"on a bound over {_pinned_fraction(k):.0%} of its nearest leg, its ground speed giving"
        return WindSide(spec.id, direction, False, f"{gust}, under {GUST_FAIL_SIGMAS:g} sigma ({pinned})", data)
    if k < GUST_WARN_SIGMAS:
        return WindSide(spec.id, direction, True, f"{gust} (on a bound {_pinned_fraction(k):.0%} of a leg)", data, True)
    return WindSide(spec.id, direction, True, f"{steady_why}; {gust}", data)


def _pinned_fraction(k: float) -> float:
    """P(u > k sigma) for a Gaussian gust: the share of time the hold sits on the bound."""
    return 0.5 * math.erfc(k / math.sqrt(2.0))


def tree_wind_sides(
    specs, direction: int, omega_abs: float, wind_mps: float, mode: str, turbulence: str = "none"
) -> list[WindSide]:
    """Every aircraft of one leader's tree (``specs``: the leader and the followers rooted at it,
    all flying the leader's rate) in ``direction``."""
    return [wind_side(s, direction, omega_abs, wind_mps, mode, turbulence) for s in specs]


def design_wind(scenario) -> float:
    """The design wind speed (m/s), 0 without ``[wind]``."""
    return scenario.wind.design_speed_mps if scenario.wind is not None else 0.0


def design_turbulence(scenario) -> str:
    """The ``[wind] turbulence`` level, "none" without ``[wind]``."""
    return scenario.wind.turbulence if scenario.wind is not None else "none"
