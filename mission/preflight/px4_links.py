"""A PX4's link-loss failsafes, said for this swarm: pure, as :mod:`mission.preflight.px4`
(docs/reference/px4.md#what-mission-preflight-says-about-a-px4).

The agent flies OFFBOARD. PX4's RC-loss failsafe (NAV_RCL_ACT after COM_RC_LOSS_T) and its
ground-station-loss failsafe (NAV_DLL_ACT after COM_DL_LOSS_T) act in OFFBOARD unless
COM_RCL_EXCEPT / COM_DLL_EXCEPT has bit 2 (Offboard) set; COM_RC_IN_MODE 4 (stick input
disabled) raises no RC-loss failsafe at all; NAV_DLL_ACT 0 disables the GCS one, and the GCS
timer only runs once a HEARTBEAT of type GCS was heard (the agent's onboard-controller
heartbeats do not feed it). Sources: ``failsafe/failsafe.cpp`` ``checkStateAndMode``,
``isFailsafeIgnored``, ``fromNavDllOrRclActParam``; ``Commander.cpp`` ``dataLinkCheck``
(vehicles/px4/failsafe.py emulates them).

When one acts, the agent's steering ends (the mode leaves OFFBOARD: the pilot's override): after
COM_FAIL_ACT_T in Hold, Hold (1) circles where it is at its own altitude, a go; Return (2) flies
home at RTL_RETURN_ALT, a go only when that is the aircraft's own layer (it then crosses the
others' tracks but never their layers); Land (3), Terminate (5) and Disarm (6) bring it down
among a circling swarm with no pilot: a no-go.
"""

from mission.preflight import checks as ap
from vehicles.px4 import failsafe as fs
from vehicles.px4.params import int_of_float_bits

LINK_LOSS_PARAMS = (
    "NAV_RCL_ACT", "NAV_DLL_ACT", "COM_RC_LOSS_T", "COM_DL_LOSS_T", "COM_RCL_EXCEPT", "COM_DLL_EXCEPT",
    "COM_RC_IN_MODE", "COM_FAIL_ACT_T",
)  # fmt: skip
ACTION_WORDS = {
    fs.ACT_DISABLED: "disabled",
    fs.ACT_HOLD: "Hold (circles where it is)",
    fs.ACT_RTL: "Return (flies home)",
    fs.ACT_LAND: "Land",
    fs.ACT_TERMINATE: "Terminate (motors off, falls)",
    fs.ACT_DISARM: "Disarm (falls)",
}
INT_PARAMS = ("NAV_RCL_ACT", "NAV_DLL_ACT", "COM_DL_LOSS_T", "COM_RCL_EXCEPT", "COM_DLL_EXCEPT", "COM_RC_IN_MODE")


def _value(vehicle, name: str) -> float | None:
    """PX4 sends INT32 parameters bytewise; REAL32 ones as they are."""
    v = vehicle.params.get(name)
    if v is None:
        return None
    return int_of_float_bits(v) if name in INT_PARAMS else v


def check_rc_lost(vehicle, altitude_m: float):
    expected = (
        "in OFFBOARD: COM_RC_IN_MODE 4 or COM_RCL_EXCEPT bit 2 (RC loss ignored), else NAV_RCL_ACT 1 (Hold) "
        f"or 2 (Return at this aircraft's layer, RTL_RETURN_ALT {altitude_m:g} m)"
    )
    names = ("NAV_RCL_ACT", "COM_RC_LOSS_T", "COM_RCL_EXCEPT", "COM_RC_IN_MODE")
    act, timeout, exc, rc_in = (_value(vehicle, n) for n in names)
    if act is None or timeout is None or exc is None:
        return ap.Check("RC lost", False, ap._absent(vehicle, "NAV_RCL_ACT/COM_RC_LOSS_T/COM_RCL_EXCEPT"), expected)
    if rc_in == fs.RC_IN_DISABLED:
        return ap.Check("RC lost", True, "COM_RC_IN_MODE 4 (stick input disabled): no RC-loss failsafe", expected)
    head = f"after COM_RC_LOSS_T {timeout:g} s without RC"
    return _link_loss("RC lost", vehicle, "NAV_RCL_ACT", act, "COM_RCL_EXCEPT", int(exc), head, altitude_m, expected)


def check_gcs_lost(vehicle, altitude_m: float):
    expected = (
        "in OFFBOARD: NAV_DLL_ACT 0 (disabled) or COM_DLL_EXCEPT bit 2 (ignored), else NAV_DLL_ACT 1 (Hold) "
        f"or 2 (Return at this aircraft's layer, RTL_RETURN_ALT {altitude_m:g} m)"
    )
    act, timeout, exc = (_value(vehicle, n) for n in ("NAV_DLL_ACT", "COM_DL_LOSS_T", "COM_DLL_EXCEPT"))
    if act is None or timeout is None or exc is None:
        return ap.Check("GCS lost", False, ap._absent(vehicle, "NAV_DLL_ACT/COM_DL_LOSS_T/COM_DLL_EXCEPT"), expected)
    if act == fs.ACT_DISABLED:
        return ap.Check("GCS lost", True, "NAV_DLL_ACT 0: no GCS-loss failsafe; it keeps flying as before", expected)
    head = f"after COM_DL_LOSS_T {timeout:g} s without a GCS heartbeat (once one was heard)"
    return _link_loss("GCS lost", vehicle, "NAV_DLL_ACT", act, "COM_DLL_EXCEPT", int(exc), head, altitude_m, expected)


def _link_loss(item, vehicle, act_name, act, exc_name, exc, head, altitude_m, expected):
    """One link's loss in OFFBOARD: excepted, or its action and whether that is safe here."""
    if exc & fs.EXCEPT_OFFBOARD:
        found = f"{exc_name} {exc} (bit 2): OFFBOARD ignores the loss; the agent keeps steering"
        return ap.Check(item, True, found, expected)
    words = ACTION_WORDS.get(act, f"action {act}")
    delay = _value(vehicle, "COM_FAIL_ACT_T")
    then = f"Hold {delay:g} s (COM_FAIL_ACT_T), then " if delay else ""
    found = f"{head}: {then}{act_name} {act}, {words}; the agent's steering ends"
    problems = []
    if act not in fs.FLOWN:
        problems.append("no pilot here: it comes down among the swarm")
    elif act == fs.ACT_RTL:
        problem = return_layer_problem(vehicle, altitude_m)
        if problem:
            problems.append(problem)
        else:
            found += f", home at RTL_RETURN_ALT {altitude_m:g} m (its own layer)"
    elif "NAV_LOITER_RAD" in vehicle.params:
        found += f", at NAV_LOITER_RAD {vehicle.params['NAV_LOITER_RAD']:g} m, at its own altitude"
    if problems:
        found += "; " + "; ".join(problems)
    return ap.Check(item, not problems, found, expected)


def return_layer_problem(vehicle, altitude_m: float) -> str | None:
    """Return flies home at RTL_RETURN_ALT: through the other aircraft's layers unless it is this one's."""
    rtl = vehicle.params.get("RTL_RETURN_ALT")
    if rtl is None or abs(rtl - altitude_m) > ap.METRE_TOL:
        have = f"{rtl:g} m" if rtl is not None else "unknown"
        return f"RTL_RETURN_ALT {have} is not this aircraft's layer ({altitude_m:g} m): it returns through the others'"
    return None
