"""A px4 vehicle's initial parameters from its scenario.

Ours: Return at the aircraft's own scenario altitude (RTL_RETURN_ALT), so that aircraft that
return home keep their layers, as the arduplane profile does with RTL_ALTITUDE. The scenario's
``[safety]`` fence maps onto PX4's geofence: fence_radius -> GF_MAX_HOR_DIST, fence_alt_max ->
GF_MAX_VER_DIST, fence_action rtl/report -> GF_ACTION 3 (Return) / 1 (warning). PX4's geofence has
no floor (fence_alt_min: not mapped, mission preflight says so). fs_long_action says what the
aircraft does on its own when it loses its controller: on PX4 that is the offboard-loss fallback,
COM_OBL_RC_ACT ("loiter" -> 5 Hold, "rtl" -> 3 Return, "glide" -> 2 Stabilized); fs_long_timeout
is ArduPlane's GCS-loss delay, not COM_OF_LOSS_T, so it is not mapped; PX4's own link-loss
failsafes (NAV_RCL_ACT, NAV_DLL_ACT) keep PX4's defaults.
"""

from . import facts

FS_LONG_TO_OBL = {"loiter": 5.0, "rtl": 3.0, "glide": 2.0}


def scenario_params(scenario, vehicle_id: int) -> dict[str, float]:
    out = {"RTL_RETURN_ALT": float(scenario.vehicle(vehicle_id).altitude_m)}
    safety = getattr(scenario, "safety", None)
    if safety is None:
        return out
    if safety.fence_radius is not None:
        out["GF_MAX_HOR_DIST"] = float(safety.fence_radius)
    if safety.fence_alt_max is not None:
        out["GF_MAX_VER_DIST"] = float(safety.fence_alt_max)
    if safety.fence_action is not None:
        out["GF_ACTION"] = float(facts.GF_RTL if safety.fence_action == "rtl" else facts.GF_WARN)
    if safety.fs_long_action is not None:
        out["COM_OBL_RC_ACT"] = FS_LONG_TO_OBL[safety.fs_long_action]
    return out
