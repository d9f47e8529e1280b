"""Initial state of one scenario vehicle for a physics backend (geodetic via :mod:`vehicles.geodesy`)."""

import math

from vehicles.backend import InitialState
from vehicles.errors import VehicleConfigError
from vehicles.geodesy import LocalFrame


def initial_state(scenario, vehicle_id: int, wind_ne_mps: tuple[float, float] | None = None) -> InitialState:
    """``InitialState`` of vehicle ``vehicle_id``: its ENU start (scenario origin), altitude above
    the origin, MAVLink yaw ``pi/2 - gamma``, airspeed and physical bank limits, and the
    scenario's ``[wind]`` (steady wind and turbulence; ``wind_ne_mps`` overrides the steady part).

    ``scenario`` is any object shaped like ``mission.scenario.Scenario`` (duck-typed: ``vehicles``
    does not import ``mission``)."""
    try:
        spec = scenario.vehicle(vehicle_id)
    except KeyError:
        raise VehicleConfigError(
            f"{scenario.source}: no vehicle with id {vehicle_id} (ids: {list(scenario.ids)})"
        ) from None
    origin = scenario.world.origin
    east, north = spec.position_m
    frame = LocalFrame(float(origin.lat_deg), float(origin.lon_deg), float(origin.alt_m))
    lat, lon, alt = frame.to_geodetic(float(east), float(north), float(spec.altitude_m))
    left_deg, right_deg = spec.bank_limits_deg
    wind = getattr(scenario, "wind", None)
    if wind_ne_mps is None:
        east_w, north_w = wind.velocity_enu if wind is not None else (0.0, 0.0)
        wind_ne_mps = (north_w, east_w)
    return InitialState(
        lat_deg=float(lat),
        lon_deg=float(lon),
        alt_m=float(alt),
        origin_alt_m=float(origin.alt_m),
        yaw_rad=math.pi / 2 - spec.gamma_rad,
        airspeed_mps=float(spec.speed_mps),
        bank_left_limit_rad=math.radians(left_deg),
        bank_right_limit_rad=math.radians(right_deg),
        wind_ne_mps=(float(wind_ne_mps[0]), float(wind_ne_mps[1])),
        turbulence=wind.turbulence if wind is not None else "none",
        turbulence_seed=int(wind.seed) if wind is not None else 1,
        vehicle_id=int(vehicle_id),
    )
