"""The ground-frame law on one aircraft (docs/guides/wind.md): from the course rate the guidance
asks for to a bank setpoint and an airspeed setpoint. No I/O.

The aircraft's crab comes from its own telemetry (ATTITUDE yaw against the course of the
GLOBAL_POSITION_INT velocity), so no wind estimate is needed: the hold is a loop on GPS ground
speed. The airspeed setpoint leads the airspeed by what the hold wants gained over the
autopilot's speed time constant (a first-order TECS following it then changes airspeed at the
hold's rate), within the airspeed range; GUIDED_CHANGE_SPEED carries the rate limit as well.
The course hold flies ``u - k_c e`` as the engines do, ``e`` estimated by mission.agent.course_hold.
"""

import math
from dataclasses import dataclass

from mission.guidance import wind
from mission.guidance.rebind import scalar

controls = scalar(wind.controls)
bank_from_lateral = scalar(wind.bank_from_lateral)
ground_rates = scalar(wind.ground_rates)

# Seconds the airspeed setpoint leads the airspeed: about a TECS speed loop's time constant
# (ArduPlane TECS_TIME_CONST defaults to 5 s for height; its speed loop is faster, ~2 s).
SETPOINT_LEAD_S = 2.0


@dataclass(frozen=True)
class WindSteerParams:
    """One aircraft's ground-speed hold: its scenario speed (held over ground), airspeed range,
    lateral-acceleration limits from its bank limits (m/s^2, + left) and airspeed rate limit."""

    ground_speed_mps: float
    airspeed_min_mps: float
    airspeed_max_mps: float
    lat_min_mps2: float
    lat_max_mps2: float
    rate_max_mps2: float = wind.AIRSPEED_RATE_MAX


@dataclass(frozen=True)
class WindSteer:
    """``bank_rad`` (+ right), ``airspeed_mps`` setpoint, whether the hold saturated, the
    course rate (rad/s, + left) the two ask for: ``u`` unless the bank limit clipped it (the
    course hold's reference integrates it, mission.agent.course_hold), and the course error
    (rad) the hold flew out for it (the flight log's ``ce``)."""

    bank_rad: float
    airspeed_mps: float
    saturated: bool
    course_rate_radps: float
    course_error_rad: float = 0.0


def steer_in_wind(
    p: WindSteerParams,
    u: float,
    ground_speed: float,
    airspeed: float,
    heading: float,
    course: float,
    course_error: float = 0.0,
):
    """The bank and airspeed setpoint that fly the law's command ``u`` (rad/s, + left) at ground
    speed ``p.ground_speed_mps`` (as ``u V_g / v``, its path, where the airspeed is pinned on its
    range: mission.guidance.wind.path_rate), with the course hold flying out ``course_error``
    (rad, the gusts' swing of the course: mission.agent.course_hold) as the engines do
    (``u - k_c e``); ``heading``/``course`` CCW from east (rad), speeds m/s."""
    lo, hi = p.airspeed_min_mps, p.airspeed_max_mps
    u = wind.path_rate(wind.MODE_GROUND, p.ground_speed_mps, ground_speed, airspeed, u, lo, hi)
    u = wind.course_hold(wind.MODE_GROUND, u, course_error)
    crab = heading - course
    cos_c, sin_c = math.cos(crab), math.sin(crab)
    rate, lat, demand = controls(
        wind.MODE_GROUND, p.ground_speed_mps, ground_speed, airspeed, u, cos_c, sin_c, p.airspeed_min_mps,
        p.airspeed_max_mps, p.lat_min_mps2, p.lat_max_mps2,
    )  # fmt: skip
    setpoint = min(max(airspeed + SETPOINT_LEAD_S * rate, p.airspeed_min_mps), p.airspeed_max_mps)
    want_lat = (ground_speed * u - rate * sin_c) / max(cos_c, wind.CRAB_COS_MIN)
    saturated = rate != demand or lat != want_lat
    told = float(ground_rates(ground_speed, rate, lat, cos_c, sin_c)[0])
    return WindSteer(float(bank_from_lateral(lat)), float(setpoint), bool(saturated), told, float(course_error))


def wind_steer_params(scenario, spec) -> WindSteerParams | None:
    """The hold of vehicle ``spec``, or None unless the scenario has ``[wind]`` in ground mode
    (without one, the agent flies exactly as before wind existed)."""
    if scenario.wind is None or scenario.guidance.wind_mode != "ground":
        return None
    left, right = spec.bank_limits_deg
    g = wind.G_MPS2
    lo, hi = spec.airspeed_bounds
    return WindSteerParams(spec.speed_mps, lo, hi, -g * math.tan(math.radians(right)), g * math.tan(math.radians(left)))
