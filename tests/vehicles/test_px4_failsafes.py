"""PX4's RC-loss (NAV_RCL_ACT) and data-link-loss (NAV_DLL_ACT) failsafes (docs/reference/px4.md),
one test per cited behaviour: the pure state machine (vehicles/px4/failsafe.py) and the px4
vehicle acting on it."""

import pytest

from vehicles.mavlink_profile import mavlink as M
from vehicles.px4 import facts
from vehicles.px4.failsafe import ACT_DISABLED, ACT_HOLD, ACT_RTL, EXCEPT_AUTO, EXCEPT_OFFBOARD, Px4Failsafes

from .test_px4 import ATT_THRUST_MASK, fly, level_q, px4, set_mode  # noqa: F401 (px4 is a fixture)

DT = 0.05


def params(**over) -> dict:
    return {**facts.DEFAULTS, **over}


def run(f: Px4Failsafes, p: dict, mode: str, seconds: float, start_s: float, armed: bool = True):
    """Step ``f`` for ``seconds`` from ``start_s``, the mode following its decisions; returns
    (mode, decisions, end time)."""
    seen, now = [], start_s
    for _ in range(round(seconds / DT)):
        now += DT
        for d in f.update(now, p, mode, armed):
            seen.append(d)
            mode = d.mode or mode
    return mode, seen, now


def test_rc_loss_holds_com_fail_act_t_then_returns_with_nav_rcl_act_2():
    # failsafe.cpp fromNavDllOrRclActParam (2 Return); framework.cpp: Hold for COM_FAIL_ACT_T first.
    f, p = Px4Failsafes(), params()
    mode, _, t = run(f, p, "OFFBOARD", 1.0, 0.0)
    f.rc(False, t)
    mode, seen, t = run(f, p, "OFFBOARD", 0.4, t)
    assert mode == "OFFBOARD" and not seen  # within COM_RC_LOSS_T 0.5 s
    mode, seen, t = run(f, p, mode, 1.0, t)
    assert mode == "AUTO.LOITER" and [d.text for d in seen][0] == "Manual control lost"
    mode, seen, t = run(f, p, mode, 4.0, t)
    assert mode == "AUTO.LOITER"  # still in the COM_FAIL_ACT_T hold
    mode, seen, t = run(f, p, mode, 1.0, t)
    assert mode == "AUTO.RTL" and f.any and seen[-1].cause == "rc"


def test_rc_loss_with_nav_rcl_act_1_holds():
    f, p = Px4Failsafes(), params(NAV_RCL_ACT=ACT_HOLD)
    f.rc(False, 0.0)
    mode, seen, _ = run(f, p, "OFFBOARD", 2.0, 0.0)
    assert mode == "AUTO.LOITER" and seen[-1].text == "Failsafe: manual control loss, Hold"


def test_rc_back_before_the_action_returns_to_the_users_mode():
    # framework.cpp checkFailsafe: a condition that clears before activation leaves no action.
    f, p = Px4Failsafes(), params()
    f.rc(False, 0.0)
    mode, _, t = run(f, p, "OFFBOARD", 2.0, 0.0)
    assert mode == "AUTO.LOITER"
    f.rc(True, t)
    mode, seen, t = run(f, p, mode, 0.2, t)
    assert mode == "OFFBOARD" and not f.any and seen[-1].reason == "failsafe_cleared"


def test_rc_back_after_the_action_keeps_it_until_the_user_changes_mode():
    # ClearCondition::OnModeChangeOrDisarm: the link coming back does not undo the Return.
    f, p = Px4Failsafes(), params(COM_FAIL_ACT_T=0.0)
    f.rc(False, 0.0)
    mode, _, t = run(f, p, "OFFBOARD", 1.0, 0.0)
    assert mode == "AUTO.RTL"
    f.rc(True, t)
    mode, _, t = run(f, p, mode, 2.0, t)
    assert mode == "AUTO.RTL" and f.any
    f.user_mode_change()
    assert not f.any


@pytest.mark.parametrize(
    ("mode", "exceptions", "acts"),
    [("OFFBOARD", EXCEPT_OFFBOARD, False), ("OFFBOARD", EXCEPT_AUTO, True), ("AUTO.LOITER", EXCEPT_AUTO, False)],
)
def test_com_rcl_except_ignores_rc_loss_in_its_modes(mode, exceptions, acts):
    # failsafe.cpp isFailsafeIgnored: bit 1 Hold (the auto modes), bit 2 Offboard.
    f, p = Px4Failsafes(), params(COM_RCL_EXCEPT=exceptions, COM_FAIL_ACT_T=0.0)
    f.rc(False, 0.0)
    end, _, _ = run(f, p, mode, 2.0, 0.0)
    assert (end == "AUTO.RTL") is acts


def test_rc_input_disabled_or_lost_at_arming_raises_no_failsafe():
    # checkStateAndMode: COM_RC_IN_MODE 4; _manual_control_lost_at_arming.
    f, p = Px4Failsafes(), params(COM_RC_IN_MODE=4, COM_FAIL_ACT_T=0.0)
    f.rc(False, 0.0)
    assert run(f, p, "OFFBOARD", 2.0, 0.0)[0] == "OFFBOARD"
    f, p = Px4Failsafes(), params(COM_FAIL_ACT_T=0.0)
    f.rc(False, 0.0)
    mode, _, t = run(f, p, "OFFBOARD", 1.0, 0.0, armed=False)
    assert run(f, p, mode, 2.0, t, armed=True)[0] == "OFFBOARD"


def test_gcs_loss_counts_only_after_a_gcs_heartbeat_and_acts_with_nav_dll_act():
    # Commander::dataLinkCheck: the timer runs from the first GCS heartbeat; NAV_DLL_ACT 0 is off.
    f, p = Px4Failsafes(), params(NAV_DLL_ACT=ACT_RTL, COM_FAIL_ACT_T=0.0)
    assert run(f, p, "OFFBOARD", 30.0, 0.0)[0] == "OFFBOARD"  # no GCS ever: never lost
    f.gcs_heartbeat(30.0)
    mode, seen, t = run(f, p, "OFFBOARD", 9.9, 30.0)
    assert mode == "OFFBOARD" and not f.gcs_lost
    mode, seen, t = run(f, p, mode, 0.5, t)
    assert mode == "AUTO.RTL" and "Connection to ground station lost" in [d.text for d in seen]
    f2, p2 = Px4Failsafes(), params(NAV_DLL_ACT=ACT_DISABLED)
    f2.gcs_heartbeat(0.0)
    mode, seen, _ = run(f2, p2, "OFFBOARD", 12.0, 0.0)
    assert mode == "OFFBOARD" and f2.gcs_lost and not f2.any  # lost, said, no action


def test_gcs_loss_while_disarmed_raises_no_failsafe():
    f, p = Px4Failsafes(), params(NAV_DLL_ACT=ACT_HOLD)
    f.gcs_heartbeat(0.0)
    assert run(f, p, "STABILIZED", 12.0, 0.0, armed=False)[0] == "STABILIZED"


def test_rc_and_gcs_lost_the_worse_action_wins():
    f, p = Px4Failsafes(), params(NAV_RCL_ACT=ACT_HOLD, NAV_DLL_ACT=ACT_RTL, COM_FAIL_ACT_T=1.0)
    f.gcs_heartbeat(0.0)
    f.rc(False, 9.0)
    assert run(f, p, "OFFBOARD", 13.0, 0.0)[0] == "AUTO.RTL"


# --- the vehicle ---------------------------------------------------------------------------------
@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
def test_the_vehicle_returns_home_on_rc_loss_in_offboard(px4):  # noqa: F811
    sp = (ATT_THRUST_MASK, level_q(), 0.6)
    fly(px4, 0.5, sp)
    assert set_mode(px4, "OFFBOARD") == M.MAV_RESULT_ACCEPTED
    px4.set_armed(True)
    px4.set_rc_link(False)
    fly(px4, 1.0, sp)
    assert px4.mode_name == "AUTO.LOITER" and px4.failsafe == "rc"
    fly(px4, 5.0, sp)
    assert px4.mode_name == "AUTO.RTL" and px4.counters["failsafe_rc"] == 2  # the hold, then Return
    (hb,) = px4._heartbeat(px4.links[0], 0.0)
    assert hb.system_status == M.MAV_STATE_CRITICAL
    assert set_mode(px4, "AUTO.LOITER") == M.MAV_RESULT_ACCEPTED and px4.failsafe == "none"


@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
def test_only_gcs_type_heartbeats_feed_the_data_link_timer(px4):  # noqa: F811
    assert px4.params.set_many({"NAV_DLL_ACT": 1}) is None
    px4.set_armed(True)
    px4.heartbeat_from(M.MAV_TYPE_ONBOARD_CONTROLLER)  # a companion computer: not a GCS
    fly(px4, 12.0)
    assert px4.mode_name == "STABILIZED"
    px4.heartbeat_from(M.MAV_TYPE_GCS)
    fly(px4, 10.5)
    assert px4.mode_name == "AUTO.LOITER" and px4.failsafe == "gcs"


@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
def test_land_terminate_disarm_link_loss_actions_are_refused(px4):  # noqa: F811
    for name, value in (("NAV_RCL_ACT", 3), ("NAV_RCL_ACT", 6), ("NAV_DLL_ACT", 5)):
        assert px4.params.set(name, value) is not None
    assert px4.params["NAV_RCL_ACT"] == 2 and px4.params["NAV_DLL_ACT"] == 0


@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
def test_link_loss_parameters_have_px4s_defaults(px4):  # noqa: F811
    # commander_params.c: NAV_RCL_ACT 2, NAV_DLL_ACT 0, COM_RC_LOSS_T 0.5, COM_DL_LOSS_T 10 (INT32),
    # COM_RCL_EXCEPT/COM_DLL_EXCEPT 0, COM_RC_IN_MODE 3, COM_FAIL_ACT_T 5.
    p = px4.params
    got = {n: p[n] for n in ("NAV_RCL_ACT", "NAV_DLL_ACT", "COM_RC_LOSS_T", "COM_DL_LOSS_T", "COM_RCL_EXCEPT",
                             "COM_DLL_EXCEPT", "COM_RC_IN_MODE", "COM_FAIL_ACT_T")}  # fmt: skip
    assert got == {"NAV_RCL_ACT": 2, "NAV_DLL_ACT": 0, "COM_RC_LOSS_T": 0.5, "COM_DL_LOSS_T": 10, "COM_RCL_EXCEPT": 0,
                   "COM_DLL_EXCEPT": 0, "COM_RC_IN_MODE": 3, "COM_FAIL_ACT_T": 5.0}  # fmt: skip
    assert p.value_message("COM_DL_LOSS_T").param_type == M.MAV_PARAM_TYPE_INT32
