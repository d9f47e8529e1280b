"""ArduPlane 4.6 facts used on both ends of the link, defined once: parameter names, their
defaults, the failsafe and fence action numbers, and the scenario ``[safety]`` mapping.

Each value names the ArduPilot source it comes from (file and function or parameter table);
``docs/reference/arduplane.md`` lists every behaviour of the vehicle's ``arduplane`` profile
with its source and its test. The mode numbers are :data:`vehicles.mavlink_profile.MODES`.

Our own extensions (what ArduPlane lacks) are named ``CN_*`` (:data:`EXTENSION_PARAMS`); the
``strict`` profile of the vehicle has none of them, as a real ArduPlane has none.
"""

from vehicles.mavlink_profile import MODES

# ArduPlane/Parameters.cpp: FS_LONG_ACTN @Values 0:Continue, 1:ReturnToLaunch, 2:Glide (FBWA
# with the throttle off in 4.6), 3:Deploy Parachute. We emulate 0..2 (no parachute).
FS_LONG_CONTINUE, FS_LONG_RTL, FS_LONG_GLIDE = 0, 1, 2
FS_LONG_ACTIONS: dict[int, str] = {FS_LONG_CONTINUE: "continue", FS_LONG_RTL: "RTL", FS_LONG_GLIDE: "glide (FBWA)"}
# ArduPlane/Parameters.cpp FS_SHORT_ACTN: 0 best guess (CIRCLE from manual modes, no change in
# AUTO/GUIDED/LOITER), 1 CIRCLE, 2 glide (FBWA), 3 disabled, 4 FBWB (not emulated: refused).
FS_SHORT_BESTGUESS, FS_SHORT_CIRCLE, FS_SHORT_GLIDE, FS_SHORT_DISABLED = 0, 1, 2, 3
FS_SHORT_ACTIONS: dict[int, str] = {0: "best guess", 1: "CIRCLE", 2: "glide (FBWA)", 3: "disabled"}
# ArduPlane/Parameters.cpp FS_GCS_ENABL: 0 off, 1 heartbeat, 2 heartbeat or RADIO_STATUS remrssi
# (no radio here: as 1), 3 heartbeat, only in AUTO.
FS_GCS_OFF, FS_GCS_HEARTBEAT, FS_GCS_HB_RSSI, FS_GCS_HB_AUTO = 0, 1, 2, 3
FS_GCS_MODES: dict[int, str] = {0: "off", 1: "heartbeat", 2: "heartbeat (+RSSI)", 3: "heartbeat, AUTO only"}
# libraries/AC_Fence/AC_Fence.cpp FENCE_ACTION: 0 report only, 1 RTL (others not emulated).
FENCE_REPORT, FENCE_RTL = 0, 1
FENCE_ACTIONS: dict[int, str] = {FENCE_REPORT: "report", FENCE_RTL: "RTL"}
# FENCE_TYPE bits (AC_Fence): 1 max altitude, 2 circle, 4 polygon (none can be loaded here, so it
# never breaches), 8 min altitude.
FENCE_ALT_MAX_BIT, FENCE_CIRCLE_BIT, FENCE_POLYGON_BIT, FENCE_ALT_MIN_BIT = 1, 2, 4, 8
FENCE_TYPES = FENCE_ALT_MAX_BIT | FENCE_CIRCLE_BIT | FENCE_POLYGON_BIT | FENCE_ALT_MIN_BIT

# The scenario's [safety] words and the parameter values they stand for.
SCENARIO_FENCE_ACTION = {"report": FENCE_REPORT, "rtl": FENCE_RTL}
# "loiter" is ArduPlane's Continue: in GUIDED the aircraft keeps loitering at its GUIDED target.
SCENARIO_FS_LONG_ACTION = {"loiter": FS_LONG_CONTINUE, "rtl": FS_LONG_RTL, "glide": FS_LONG_GLIDE}

# ArduPilot's system id of the ground station whose heartbeats hold off the GCS failsafe
# (ArduPlane/Parameters.cpp SYSID_MYGCS, default 255; MAV_GCS_SYSID from 4.7).
DEFAULT_GCS_SYSID = 255

# ArduPlane 4.6 defaults (ArduPlane/Parameters.cpp, libraries/AP_FixedWing, AC_Fence) of the
# parameters our vehicle has. Scenario-dependent ones (airspeeds, SYSID_THISMAV, ROLL_LIMIT_DEG)
# are filled in by the vehicle from its airframe.
DEFAULTS: dict[str, float] = {
    "SYSID_MYGCS": float(DEFAULT_GCS_SYSID),
    "PTCH_LIM_MAX_DEG": 20.0,
    "PTCH_LIM_MIN_DEG": -25.0,
    "WP_LOITER_RAD": 60.0,
    "RTL_RADIUS": 0.0,
    "RTL_ALTITUDE": 100.0,
    "THR_FAILSAFE": 1.0,
    "FS_SHORT_ACTN": float(FS_SHORT_BESTGUESS),
    "FS_SHORT_TIMEOUT": 1.5,
    "FS_LONG_ACTN": float(FS_LONG_CONTINUE),
    "FS_LONG_TIMEOUT": 5.0,
    "FS_GCS_ENABL": float(FS_GCS_OFF),
    "FENCE_ENABLE": 0.0,
    "FENCE_TYPE": float(FENCE_ALT_MAX_BIT | FENCE_CIRCLE_BIT | FENCE_POLYGON_BIT),
    "FENCE_RADIUS": 300.0,
    "FENCE_ALT_MIN": -10.0,
    "FENCE_ALT_MAX": 100.0,
    "FENCE_ACTION": float(FENCE_RTL),
}

# Project-only parameters (not in ArduPlane): the asymmetric bank limits of a damaged airframe
# (each only tightens the physical limit of its side) and the GUIDED steering owner.
CN_ROLL_LEFT, CN_ROLL_RIGHT, CN_STEER_OWNER = "CN_ROLL_LFT_DEG", "CN_ROLL_RGT_DEG", "CN_STEER_OWNER"
EXTENSION_PARAMS = (CN_ROLL_LEFT, CN_ROLL_RIGHT, CN_STEER_OWNER)

PROFILES = ("arduplane", "strict")  # the vehicle's profiles: with or without the CN_* extensions

GUIDED, RTL, LOITER, CIRCLE, FBWA, AUTO = (MODES[n] for n in ("GUIDED", "RTL", "LOITER", "CIRCLE", "FBWA", "AUTO"))
# Modes ArduPlane counts as "auto" for the failsafes (events.cpp failsafe_long_on_event: GUIDED
# and AUTO continue with FS_LONG_ACTN 0; the others go to RTL).
AUTO_MODES = frozenset({GUIDED, AUTO})


def long_failsafe_mode(mode: int, action: int) -> int | None:
    """The mode ArduPlane switches to on a long failsafe (RC or GCS) in ``mode`` with
    FS_LONG_ACTN ``action``, or None for no change (ArduPlane/events.cpp
    ``Plane::failsafe_long_on_event``): GUIDED/AUTO keep flying with 0, RTL with 1, glide with 2;
    manual, FBWA, CIRCLE and LOITER go to RTL with 0 or 1 and glide with 2; RTL stays."""
    if mode == RTL:
        return None
    if action == FS_LONG_GLIDE:
        return FBWA
    if mode in AUTO_MODES:
        return RTL if action == FS_LONG_RTL else None
    return RTL


def short_failsafe_mode(mode: int, action: int) -> int | None:
    """The mode of ArduPlane's short (RC) failsafe in ``mode`` with FS_SHORT_ACTN ``action``, or
    None (ArduPlane/events.cpp ``Plane::rc_failsafe_short_on_event``): CIRCLE and RTL never
    change; GUIDED/AUTO/LOITER change only for a non-zero action; manual modes and FBWA go to
    CIRCLE (0, 1) or glide (2)."""
    if mode in (CIRCLE, RTL) or action == FS_SHORT_DISABLED:
        return None
    if mode in (GUIDED, AUTO, LOITER) and action == FS_SHORT_BESTGUESS:
        return None
    return FBWA if action == FS_SHORT_GLIDE else CIRCLE


def scenario_params(scenario, vehicle_id: int) -> dict[str, float]:
    """The vehicle's initial ArduPlane parameters from the scenario's ``[safety]`` table: the
    fence (FENCE_ENABLE and a FENCE_TYPE bit per limit given), FENCE_ACTION, FS_LONG_TIMEOUT and
    FS_LONG_ACTN, and RTL at the aircraft's own scenario altitude (RTL_ALTITUDE) so that
    aircraft returning home keep their vertical separation. A scenario without ``[safety]``
    gets ArduPlane's defaults: an empty dict.

    ``scenario`` is duck-typed like ``mission.scenario.Scenario`` (vehicles does not import mission).
    """
    safety = getattr(scenario, "safety", None)
    if safety is None:
        return {}
    out = {"RTL_ALTITUDE": float(scenario.vehicle(vehicle_id).altitude_m)}
    kinds = 0
    for key, param, bit in (
        ("fence_alt_max", "FENCE_ALT_MAX", FENCE_ALT_MAX_BIT),
        ("fence_radius", "FENCE_RADIUS", FENCE_CIRCLE_BIT),
        ("fence_alt_min", "FENCE_ALT_MIN", FENCE_ALT_MIN_BIT),
    ):
        value = getattr(safety, key)
        if value is not None:
            out[param] = float(value)
            kinds |= bit
    if kinds:
        out["FENCE_ENABLE"], out["FENCE_TYPE"] = 1.0, float(kinds)
    if safety.fence_action is not None:
        out["FENCE_ACTION"] = float(SCENARIO_FENCE_ACTION[safety.fence_action])
    if safety.fs_long_timeout is not None:
        out["FS_LONG_TIMEOUT"] = float(safety.fs_long_timeout)
    if safety.fs_long_action is not None:
        out["FS_LONG_ACTN"] = float(SCENARIO_FS_LONG_ACTION[safety.fs_long_action])
    return out
