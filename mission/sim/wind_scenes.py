"""Scenarios put into a wind: for the wind bench, the sweep's ``--wind`` and the tests."""

import dataclasses

from mission.scenario.model import Scenario, WindSettings


def with_wind(
    scenario: Scenario,
    speed_mps: float,
    from_deg: float,
    turbulence: str = "none",
    seed: int = 1,
    mode: str | None = None,
    airspeed_scale: tuple[float, float] | None = None,
) -> Scenario:
    """``scenario`` in a ``[wind]`` of ``speed_mps`` from ``from_deg`` (design speed = speed);
    ``mode`` overrides ``wind_mode``; ``airspeed_scale`` sets every vehicle's airspeed range to
    that multiple of its speed (the default [0.7, 1.3] covers w/V up to 0.3 only just)."""
    wind = WindSettings(float(speed_mps), float(from_deg) % 360.0, float(speed_mps), turbulence, int(seed))
    guidance = scenario.guidance if mode is None else dataclasses.replace(scenario.guidance, wind_mode=mode)
    vehicles = scenario.vehicles
    if airspeed_scale is not None:
        lo, hi = airspeed_scale
        vehicles = tuple(
            dataclasses.replace(v, airspeed_range_mps=(lo * v.speed_mps, hi * v.speed_mps)) for v in vehicles
        )
    return dataclasses.replace(scenario, wind=wind, guidance=guidance, vehicles=vehicles)
