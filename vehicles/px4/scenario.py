"""A px4 vehicle's initial parameters from its scenario.

Ours: Return at the aircraft's own scenario altitude (RTL_RETURN_ALT), so that aircraft that
return home keep their layers, as the arduplane profile does with RTL_ALTITUDE. The scenario's
``[safety]`` fence and FS_LONG_* keys are ArduPlane's; PX4's geofence (GF_*) and datalink
failsafe (NAV_DLL_ACT) are not emulated, so they are not mapped.
"""


def scenario_params(scenario, vehicle_id: int) -> dict[str, float]:
    return {"RTL_RETURN_ALT": float(scenario.vehicle(vehicle_id).altitude_m)}
