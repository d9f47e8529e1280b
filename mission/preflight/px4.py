"""The go/no-go list of a PX4 fixed-wing (HEARTBEAT.autopilot 12): pure, as
:mod:`mission.preflight.checks` is for ArduPilot, with PX4's parameter names
(docs/reference/px4.md).

What the agent needs: PX4 1.14 or later (the offboard checks and failsafe framework it relies
on), the system id (MAV_SYS_ID), a roll limit (FW_R_LIM) and airspeed range (FW_AIRSPD_MIN/MAX)
that fit the scenario, GPS and home, and the contingency when the agent stops: after
COM_OF_LOSS_T without setpoints PX4 switches to COM_OBL_RC_ACT's mode. Hold (5) circles where it
is and Return (3) circles home at RTL_RETURN_ALT: a go when that is the aircraft's own layer.
Position, Altitude and Stabilized fly straight on (a fly-away with no pilot), Land, Terminate and
Disarm come down: each a no-go. Then RC lost and GCS lost: PX4's link-loss failsafes in OFFBOARD
(:mod:`mission.preflight.px4_links`). PX4 sends INT32 parameters bytewise (``int_of_float_bits``).
"""

from mission.preflight import checks as ap
from mission.preflight.px4_links import check_gcs_lost, check_rc_lost
from vehicles.px4 import facts
from vehicles.px4.params import int_of_float_bits

MIN_VERSION = (1, 14)
SAFE_FALLBACKS = (facts.OBL_HOLD, facts.OBL_RTL)
LOSS_TIMEOUT_MAX_S = 5.0  # longer: a frozen agent's last attitude is flown that long


def px4_checks(vehicle, bus, scenario, vehicle_id: int) -> list:
    spec = scenario.vehicle(vehicle_id)
    checks = [
        ap.check_link(vehicle),
        ap.check_fixed_wing(vehicle),
        check_firmware(vehicle),
        check_system_id(vehicle, vehicle_id),
        check_roll_limit(vehicle, spec.bank_limits_deg),
        check_airspeed(vehicle, spec.speed_mps),
        ap.check_gps(vehicle),
        ap.check_home(vehicle, scenario.world.origin),
        check_agent_lost(vehicle, spec.altitude_m),
        check_gcs_lost(vehicle, spec.altitude_m),
        check_rc_lost(vehicle, spec.altitude_m),
        check_fence(vehicle, scenario.safety),
        ap.check_signing(vehicle),
    ]
    if bus is not None:
        checks.append(ap.check_bus(bus, vehicle_id))
    return checks


def _int(vehicle, name: str) -> int | None:
    value = vehicle.params.get(name)
    return None if value is None else int_of_float_bits(value)


def check_firmware(vehicle):
    expected = f"PX4 (MAV_AUTOPILOT 12), version {MIN_VERSION[0]}.{MIN_VERSION[1]} or later in AUTOPILOT_VERSION"
    if vehicle.flight_sw_version is None:
        return ap.Check("firmware", False, f"PX4, {ap._absent(vehicle, 'AUTOPILOT_VERSION')}", expected)
    v = vehicle.flight_sw_version
    ok = ((v >> 24) & 0xFF, (v >> 16) & 0xFF) >= MIN_VERSION
    return ap.Check("firmware", ok, f"PX4 {ap.firmware_text(v)}", expected)


def check_system_id(vehicle, vehicle_id: int):
    expected = f"{vehicle_id} (the scenario id; MAV_SYS_ID)"
    if vehicle.system_id is None:
        return ap.Check("system id", False, ap._unread(vehicle), expected)
    found, ok = f"heartbeat from {vehicle.system_id}", vehicle.system_id == vehicle_id
    sysid = _int(vehicle, "MAV_SYS_ID")
    if sysid is not None:
        found += f", MAV_SYS_ID {sysid}"
        ok = ok and sysid == vehicle_id
    return ap.Check("system id", ok, found, expected)


def check_roll_limit(vehicle, bank_limits_deg):
    need = max(bank_limits_deg)
    expected = f"FW_R_LIM >= {need:g} deg (the scenario's larger bank limit; the agent clips each side itself)"
    if "FW_R_LIM" not in vehicle.params:
        return ap.Check("roll limit", False, ap._absent(vehicle, "FW_R_LIM parameter"), expected)
    value = vehicle.params["FW_R_LIM"]
    return ap.Check("roll limit", value >= need - ap.DEGREE_TOL, f"FW_R_LIM {value:g}", expected)


def check_airspeed(vehicle, speed_mps: float):
    p = vehicle.params
    expected = f"FW_AIRSPD_MIN <= {speed_mps:g} m/s (the scenario speed) <= FW_AIRSPD_MAX"
    if "FW_AIRSPD_MIN" not in p or "FW_AIRSPD_MAX" not in p:
        return ap.Check("airspeed", False, ap._absent(vehicle, "FW_AIRSPD_MIN/MAX parameters"), expected)
    lo, hi = p["FW_AIRSPD_MIN"], p["FW_AIRSPD_MAX"]
    return ap.Check("airspeed", lo <= speed_mps <= hi, f"FW_AIRSPD_MIN {lo:g}, FW_AIRSPD_MAX {hi:g} m/s", expected)


def check_agent_lost(vehicle, altitude_m: float):
    """After COM_OF_LOSS_T without setpoints: COM_OBL_RC_ACT's mode, said in words."""
    expected = (
        f"COM_OBL_RC_ACT 5 (Hold) or 3 (Return at this aircraft's layer, RTL_RETURN_ALT {altitude_m:g} m); "
        f"0 < COM_OF_LOSS_T <= {LOSS_TIMEOUT_MAX_S:g} s"
    )
    p = vehicle.params
    action, timeout = _int(vehicle, "COM_OBL_RC_ACT"), p.get("COM_OF_LOSS_T")
    if action is None or timeout is None:
        return ap.Check("agent lost", False, ap._absent(vehicle, "COM_OBL_RC_ACT/COM_OF_LOSS_T parameters"), expected)
    words = facts.OBL_WORDS.get(action, {6: "Terminate", 7: "Disarm"}.get(action, f"action {action}"))
    found = f"after COM_OF_LOSS_T {timeout:g} s without setpoints: COM_OBL_RC_ACT {action}, {words}"
    problems = []
    if not 0.0 < timeout <= LOSS_TIMEOUT_MAX_S:
        problems.append("OFFBOARD never available" if timeout <= 0 else "the last setpoint flown too long")
    if action not in SAFE_FALLBACKS:
        problems.append("no pilot here: it flies away or comes down")
    elif action == facts.OBL_RTL:
        rtl = p.get("RTL_RETURN_ALT")
        if rtl is None or abs(rtl - altitude_m) > ap.METRE_TOL:
            problems.append(f"RTL_RETURN_ALT {rtl if rtl is not None else 'unknown'} is not this aircraft's layer")
    elif "NAV_LOITER_RAD" in p:
        found += f" at NAV_LOITER_RAD {p['NAV_LOITER_RAD']:g} m, at its own altitude"
    if problems:
        found += "; " + "; ".join(problems)
    return ap.Check("agent lost", not problems, found, expected)


def check_fence(vehicle, safety):
    """The scenario's [safety] fence on PX4's geofence: fence_radius = GF_MAX_HOR_DIST,
    fence_alt_max = GF_MAX_VER_DIST, fence_action rtl = GF_ACTION 3. PX4's geofence has no floor:
    a fence_alt_min is said not to be enforced (a go: the layers' altitude hold is the agent's)."""
    if safety is None or not safety.has_fence:
        return ap.Check("fence", True, "no fence asked for", "none (the scenario has no [safety] fence)")
    p = vehicle.params
    want = {}
    if safety.fence_radius is not None:
        want["GF_MAX_HOR_DIST"] = safety.fence_radius
    if safety.fence_alt_max is not None:
        want["GF_MAX_VER_DIST"] = safety.fence_alt_max
    expected = ", ".join(f"{k} {v:g}" for k, v in want.items())
    action = _int(vehicle, "GF_ACTION")
    if safety.fence_action is not None:
        expected += f", GF_ACTION {facts.GF_RTL if safety.fence_action == 'rtl' else facts.GF_WARN}"
    found, ok = [], True
    for name, value in want.items():
        have = p.get(name)
        found.append(f"{name} {have:g}" if have is not None else f"no {name}")
        ok = ok and have is not None and abs(have - value) <= ap.METRE_TOL
    found.append(f"GF_ACTION {action}")
    if safety.fence_action == "rtl":
        ok = ok and action == facts.GF_RTL
    if safety.fence_alt_min is not None:
        found.append(f"fence_alt_min {safety.fence_alt_min:g} m not enforced (PX4's geofence has no floor)")
    return ap.Check("fence", ok, ", ".join(found), expected)
