"""The go/no-go list: pure functions of (VehicleFacts, BusFacts, scenario, id). No I/O.

Every ``Check`` says what was found and what was expected, so a no-go line is its own fix.
Parameter names follow ArduPlane, newest first with the older spelling as fallback
(ROLL_LIMIT_DEG / LIM_ROLL_CD in centidegrees; AIRSPEED_MIN / ARSPD_FBW_MIN; SYSID_THISMAV /
MAV_SYSID in 4.7); our vehicles also expose the asymmetric CN_ROLL_LFT_DEG / CN_ROLL_RGT_DEG.
"""

import math
from dataclasses import asdict, dataclass

from mission.preflight.contingency import CONTINGENCY_PARAMS, contingency_checks
from mission.preflight.facts import BusFacts, VehicleFacts
from vehicles.arduplane import SCENARIO_FENCE_ACTION, SCENARIO_FS_LONG_ACTION
from vehicles.px4.facts import AGENT_READS as PX4_PARAMS

MAV_TYPE_FIXED_WING = 1
MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_AUTOPILOT_PX4 = 12  # its own list: mission.preflight.px4
GPS_FIX_3D = 3
MIN_FIRMWARE_MAJOR = 4  # ArduPlane 4.x: GUIDED attitude targets and the 43000/43001 guided commands
FENCE_TYPE_BITS = {"fence_alt_max": 1, "fence_radius": 2, "fence_alt_min": 8}  # ArduPilot AC_Fence
FENCE_PARAMS = {"fence_radius": "FENCE_RADIUS", "fence_alt_min": "FENCE_ALT_MIN", "fence_alt_max": "FENCE_ALT_MAX"}
FENCE_ACTIONS = SCENARIO_FENCE_ACTION  # [safety] word -> FENCE_ACTION (vehicles.arduplane, defined once)
FS_LONG_ACTIONS = SCENARIO_FS_LONG_ACTION  # [safety] word -> FS_LONG_ACTN
METRE_TOL = 1.0
SECOND_TOL = 0.05
DEGREE_TOL = 0.05

# Every parameter a check may read, in the order the gatherer asks for them.
WANTED_PARAMS = (
    "SYSID_THISMAV",
    "MAV_SYSID",
    "ROLL_LIMIT_DEG",
    "LIM_ROLL_CD",
    "CN_ROLL_LFT_DEG",
    "CN_ROLL_RGT_DEG",
    "AIRSPEED_MIN",
    "AIRSPEED_MAX",
    "ARSPD_FBW_MIN",
    "ARSPD_FBW_MAX",
    "FS_LONG_ACTN",
    "FS_LONG_TIMEOUT",
    "FENCE_ENABLE",
    "FENCE_TYPE",
    "FENCE_ACTION",
    "FENCE_RADIUS",
    "FENCE_ALT_MIN",
    "FENCE_ALT_MAX",
    *CONTINGENCY_PARAMS,
    "MAV_SYS_ID",
    *PX4_PARAMS,  # a PX4's (mission.preflight.px4); an ArduPilot ignores reads of names it lacks
    # ... and its link-loss failsafes (mission.preflight.px4_links.LINK_LOSS_PARAMS, not imported:
    # that module imports this one; a test pins the two equal)
    "NAV_RCL_ACT",
    "NAV_DLL_ACT",
    "COM_RC_LOSS_T",
    "COM_DL_LOSS_T",
    "COM_RCL_EXCEPT",
    "COM_DLL_EXCEPT",
    "COM_RC_IN_MODE",
    "COM_FAIL_ACT_T",
)


@dataclass(frozen=True)
class Check:
    item: str
    ok: bool
    found: str
    expected: str

    def line(self) -> str:
        return f"{'GO   ' if self.ok else 'NO-GO'}  {self.item:<14} found {self.found}; expected {self.expected}"

    def as_dict(self) -> dict:
        return asdict(self)


def run_checks(vehicle: VehicleFacts, bus: BusFacts | None, scenario, vehicle_id: int, plan=None) -> list[Check]:
    """The whole list, in the order an operator reads it. ``bus`` None: bus not checked. ``plan``:
    the scenario's (``mission.plan.build_plan``; built here when not given)."""
    if vehicle.autopilot == MAV_AUTOPILOT_PX4:
        from mission.preflight.px4 import px4_checks

        return px4_checks(vehicle, bus, scenario, vehicle_id)
    spec = scenario.vehicle(vehicle_id)
    checks = [
        check_link(vehicle),
        check_fixed_wing(vehicle),
        check_firmware(vehicle),
        check_system_id(vehicle, vehicle_id),
        check_roll_limit(vehicle, spec.bank_limits_deg),
        check_airspeed(vehicle, spec.speed_mps),
        check_gps(vehicle),
        check_home(vehicle, scenario.world.origin),
        *check_failsafe(vehicle, scenario.safety),
        *check_fence(vehicle, scenario.safety),
        *contingency_checks(vehicle, plan or _plan(scenario), vehicle_id, Check),
        check_signing(vehicle),
    ]
    if bus is not None:
        checks.append(check_bus(bus, vehicle_id))
    return checks


_PLANS: dict[int, tuple] = {}  # id(scenario) -> (scenario, plan): a plan certifies gains (seconds)


def _plan(scenario):
    from mission.plan import build_plan

    cached = _PLANS.get(id(scenario))
    if cached is None or cached[0] is not scenario:
        if len(_PLANS) > 8:
            _PLANS.clear()
        cached = _PLANS[id(scenario)] = (scenario, build_plan(scenario))
    return cached[1]


def go(checks: list[Check]) -> bool:
    return all(c.ok for c in checks)


# --- one function per line -------------------------------------------------------------------
def _unread(vehicle: VehicleFacts) -> str:
    return f"nothing ({vehicle.note})" if vehicle.note else "nothing"


def _absent(vehicle: VehicleFacts, what: str) -> str:
    """Why a parameter is missing: not read at all (say why), or the autopilot has none by that name."""
    return f"not read ({vehicle.note})" if vehicle.note else f"no {what}"


def check_link(vehicle: VehicleFacts) -> Check:
    if vehicle.system_id is None:
        return Check("link", False, f"no autopilot heartbeat on {vehicle.url} ({vehicle.note or 'silent'})", "one")
    others = f", also systems {list(vehicle.other_systems)}" if vehicle.other_systems else ""
    return Check("link", True, f"autopilot system {vehicle.system_id} on {vehicle.url}{others}", "an autopilot")


def check_fixed_wing(vehicle: VehicleFacts) -> Check:
    found = _unread(vehicle) if vehicle.mav_type is None else f"MAV_TYPE {vehicle.mav_type}"
    return Check("fixed-wing", vehicle.mav_type == MAV_TYPE_FIXED_WING, found, "MAV_TYPE 1 (fixed wing)")


def firmware_text(version: int) -> str:
    major, minor, patch, kind = (version >> 24) & 0xFF, (version >> 16) & 0xFF, (version >> 8) & 0xFF, version & 0xFF
    kinds = {0: "dev", 64: "alpha", 128: "beta", 192: "rc", 255: "official"}
    return f"{major}.{minor}.{patch} {kinds.get(kind, f'type {kind}')}"


def check_firmware(vehicle: VehicleFacts) -> Check:
    expected = f"ArduPilot (MAV_AUTOPILOT 3), version {MIN_FIRMWARE_MAJOR}.x or later in AUTOPILOT_VERSION"
    if vehicle.autopilot is None:
        return Check("firmware", False, _unread(vehicle), expected)
    name = "ArduPilot" if vehicle.autopilot == MAV_AUTOPILOT_ARDUPILOTMEGA else f"MAV_AUTOPILOT {vehicle.autopilot}"
    if vehicle.flight_sw_version is None:
        return Check("firmware", False, f"{name}, {_absent(vehicle, 'AUTOPILOT_VERSION')}", expected)
    ok = vehicle.autopilot == MAV_AUTOPILOT_ARDUPILOTMEGA and (vehicle.flight_sw_version >> 24) >= MIN_FIRMWARE_MAJOR
    return Check("firmware", ok, f"{name} {firmware_text(vehicle.flight_sw_version)}", expected)


def check_system_id(vehicle: VehicleFacts, vehicle_id: int) -> Check:
    expected = f"{vehicle_id} (the scenario id; SYSID_THISMAV / MAV_SYSID)"
    if vehicle.system_id is None:
        return Check("system id", False, _unread(vehicle), expected)
    found = f"heartbeat from {vehicle.system_id}"
    ok = vehicle.system_id == vehicle_id
    for name in ("SYSID_THISMAV", "MAV_SYSID"):
        if name in vehicle.params:
            found += f", {name} {vehicle.params[name]:g}"
            ok = ok and round(vehicle.params[name]) == vehicle_id
    return Check("system id", ok, found, expected)


def check_roll_limit(vehicle: VehicleFacts, bank_limits_deg: tuple[float, float]) -> Check:
    left, right = bank_limits_deg
    need = max(left, right)
    p = vehicle.params
    expected = f">= {need:g} deg (the scenario's larger bank limit; the agent clips each side itself)"
    found, ok, seen = [], True, False
    for name, scale in (("ROLL_LIMIT_DEG", 1.0), ("LIM_ROLL_CD", 0.01)):
        if name in p:
            seen = True
            found.append(f"{name} {p[name]:g}")
            ok = ok and p[name] * scale >= need - DEGREE_TOL
            break
    # Our vehicles' per-side limits (ArduPlane has only the symmetric one).
    for name, want in (("CN_ROLL_LFT_DEG", left), ("CN_ROLL_RGT_DEG", right)):
        if name in p:
            seen = True
            found.append(f"{name} {p[name]:g}")
            ok = ok and p[name] >= want - DEGREE_TOL
    if "CN_ROLL_LFT_DEG" in p or "CN_ROLL_RGT_DEG" in p:
        expected += f"; per side >= {left:g} left, {right:g} right"
    if not seen:
        return Check("roll limit", False, _absent(vehicle, "ROLL_LIMIT_DEG or LIM_ROLL_CD parameter"), expected)
    if not ok:
        # A no-go, although `mission start --skip-preflight` would fly within the tighter limit
        # (with a warning): the scenario's plan and `mission check`'s certificate assume its own
        # limits, so either the parameter or the scenario is wrong, and a person decides which.
        expected += "; tighter limits void the scenario's plan and check: fix the parameter or the scenario"
    return Check("roll limit", ok, ", ".join(found), expected)


def check_airspeed(vehicle: VehicleFacts, speed_mps: float) -> Check:
    p = vehicle.params
    expected = f"AIRSPEED_MIN <= {speed_mps:g} m/s (the scenario speed) <= AIRSPEED_MAX"
    for lo_name, hi_name in (("AIRSPEED_MIN", "AIRSPEED_MAX"), ("ARSPD_FBW_MIN", "ARSPD_FBW_MAX")):
        if lo_name in p and hi_name in p:
            lo, hi = p[lo_name], p[hi_name]
            return Check("airspeed", lo <= speed_mps <= hi, f"{lo_name} {lo:g}, {hi_name} {hi:g} m/s", expected)
    return Check("airspeed", False, _absent(vehicle, "AIRSPEED_MIN/AIRSPEED_MAX parameters"), expected)


def check_gps(vehicle: VehicleFacts) -> Check:
    if vehicle.gps_fix_type is None:
        return Check("GPS", False, _absent(vehicle, "GPS_RAW_INT"), "a 3-D fix (GPS_RAW_INT fix_type >= 3)")
    sats = f", {vehicle.gps_satellites} satellites" if vehicle.gps_satellites is not None else ""
    return Check(
        "GPS",
        vehicle.gps_fix_type >= GPS_FIX_3D,
        f"fix_type {vehicle.gps_fix_type}{sats}",
        "a 3-D fix (GPS_RAW_INT fix_type >= 3)",
    )


def check_home(vehicle: VehicleFacts, origin=None) -> Check:
    """Any home is a go; its distance from the scenario origin is shown because ArduPlane's fence
    and RTL are about home while the scenario's fence is about the origin."""
    expected = "a home position (HOME_POSITION)"
    if vehicle.home is None:
        return Check("home", False, _absent(vehicle, "HOME_POSITION"), expected)
    lat, lon, alt = vehicle.home
    found = f"{lat:.6f}, {lon:.6f}, {alt:.1f} m AMSL"
    if origin is not None:
        found += f" ({_ground_distance_m(lat, lon, origin.lat_deg, origin.lon_deg):.0f} m from the scenario origin)"
    return Check("home", True, found, expected)


def _ground_distance_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Haversine on a sphere of the WGS-84 mean radius: plenty for "how far is home" (metres)."""
    p1, p2 = math.radians(lat1), math.radians(lat2)
    dp, dl = p2 - p1, math.radians(lon2 - lon1)
    h = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2 * 6371008.8 * math.asin(min(1.0, math.sqrt(h)))


def check_failsafe(vehicle: VehicleFacts, safety) -> list[Check]:
    p = vehicle.params
    out = []
    action = getattr(safety, "fs_long_action", None)
    want = FS_LONG_ACTIONS.get(action) if action else None
    names = {v: k for k, v in FS_LONG_ACTIONS.items()}
    if "FS_LONG_ACTN" not in p:
        out.append(Check("failsafe", False, _absent(vehicle, "FS_LONG_ACTN parameter"), _fs_expected(action)))
    else:
        value = p["FS_LONG_ACTN"]
        found = f"FS_LONG_ACTN {value:g} ({names.get(round(value), '?')})"
        out.append(Check("failsafe", want is None or round(value) == want, found, _fs_expected(action)))
    timeout = getattr(safety, "fs_long_timeout", None)
    expected = f"FS_LONG_TIMEOUT {timeout:g} s ([safety] fs_long_timeout)" if timeout is not None else "set"
    if "FS_LONG_TIMEOUT" not in p:
        out.append(Check("failsafe time", False, _absent(vehicle, "FS_LONG_TIMEOUT parameter"), expected))
    else:
        value = p["FS_LONG_TIMEOUT"]
        ok = timeout is None or abs(value - timeout) <= SECOND_TOL
        out.append(Check("failsafe time", ok, f"FS_LONG_TIMEOUT {value:g} s", expected))
    return out


def _fs_expected(action) -> str:
    if not action:
        return "set ([safety] leaves fs_long_action to the vehicle)"
    return f"FS_LONG_ACTN {FS_LONG_ACTIONS[action]} ({action}, [safety] fs_long_action)"


def check_fence(vehicle: VehicleFacts, safety) -> list[Check]:
    p = vehicle.params
    has_fence = bool(getattr(safety, "has_fence", False))
    if not has_fence:
        found = (
            f"FENCE_ENABLE {p['FENCE_ENABLE']:g}" if "FENCE_ENABLE" in p else _absent(vehicle, "FENCE_ENABLE parameter")
        )
        return [Check("fence", True, found, "anything (the scenario has no fence)")]
    asked = {key: getattr(safety, key) for key in FENCE_PARAMS if getattr(safety, key, None) is not None}
    bits = sum(FENCE_TYPE_BITS[key] for key in asked)
    expected = f"FENCE_ENABLE 1 and FENCE_TYPE with bits {bits} ({', '.join(FENCE_PARAMS[k] for k in asked)})"
    out = []
    if "FENCE_ENABLE" not in p or "FENCE_TYPE" not in p:
        out.append(Check("fence", False, _absent(vehicle, "FENCE_ENABLE/FENCE_TYPE parameters"), expected))
    else:
        enabled, kind = round(p["FENCE_ENABLE"]), round(p["FENCE_TYPE"])
        ok = enabled == 1 and kind & bits == bits
        out.append(Check("fence", ok, f"FENCE_ENABLE {enabled}, FENCE_TYPE {kind}", expected))
    for key, value in asked.items():
        name = FENCE_PARAMS[key]
        expected = f"{name} {value:g} m ([safety] {key})"
        if name not in p:
            out.append(Check("fence", False, _absent(vehicle, f"{name} parameter"), expected))
        else:
            out.append(Check("fence", abs(p[name] - value) <= METRE_TOL, f"{name} {p[name]:g} m", expected))
    action = getattr(safety, "fence_action", None)
    if action is not None:
        expected = f"FENCE_ACTION {FENCE_ACTIONS[action]} ({action}, [safety] fence_action)"
        if "FENCE_ACTION" not in p:
            out.append(Check("fence", False, _absent(vehicle, "FENCE_ACTION parameter"), expected))
        else:
            value = p["FENCE_ACTION"]
            out.append(Check("fence", round(value) == FENCE_ACTIONS[action], f"FENCE_ACTION {value:g}", expected))
    return out


def check_signing(vehicle: VehicleFacts) -> Check:
    expected = "signed frames, unsigned commands ignored (MAVLink 2 signing on, --signing-key FILE)"
    if vehicle.system_id is None:
        return Check("signing", False, _unread(vehicle), expected)
    parts = ["frames signed" if vehicle.frames_signed else "frames unsigned"]
    if vehicle.unsigned_command_answered is None:
        parts.append("unsigned command not tried")
    else:
        parts.append("unsigned command answered" if vehicle.unsigned_command_answered else "unsigned command ignored")
    if vehicle.bad_signatures:
        parts.append(f"{vehicle.bad_signatures} frames failed our key's check (wrong key?)")
    elif not vehicle.key_given:
        parts.append("no --signing-key given")
    ok = bool(vehicle.frames_signed) and vehicle.unsigned_command_answered is False and not vehicle.bad_signatures
    return Check("signing", ok and vehicle.key_given, ", ".join(parts), expected)


def check_bus(bus: BusFacts, vehicle_id: int) -> Check:
    expected = f"reachable, aircraft {vehicle_id} not yet present"
    if not bus.reachable:
        return Check("bus", False, f"{bus.where} unreachable ({bus.error})", expected)
    present = sorted(bus.alive_ids)
    found = f"{bus.where} reachable, present {present if present else 'none'}"
    return Check("bus", vehicle_id not in bus.alive_ids, found, expected)
