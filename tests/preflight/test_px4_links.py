"""A PX4's link-loss failsafes in preflight, as pure functions of the parameters it sent: what RC
loss and GCS loss do in OFFBOARD for this swarm, a no-go where the outcome is unsafe."""

import pytest

from mission.preflight import VehicleFacts
from mission.preflight.checks import WANTED_PARAMS
from mission.preflight.px4_links import INT_PARAMS, LINK_LOSS_PARAMS, check_gcs_lost, check_rc_lost
from vehicles.px4.facts import DEFAULTS
from vehicles.px4.params import float_bits_of_int

LAYER = 130.0


def facts(**changes) -> VehicleFacts:
    """PX4's defaults (commander_params.c) for the link-loss parameters, Return at our layer."""
    values = {n: DEFAULTS[n] for n in LINK_LOSS_PARAMS} | {"RTL_RETURN_ALT": LAYER, "NAV_LOITER_RAD": 80.0}
    values |= changes
    wire = {n: float_bits_of_int(int(v)) if n in INT_PARAMS else float(v) for n, v in values.items() if v is not None}
    return VehicleFacts(url="udpout:127.0.0.1:1", system_id=3, autopilot=12, params=wire)


def test_every_link_loss_parameter_is_read():
    assert set(LINK_LOSS_PARAMS) <= set(WANTED_PARAMS)


def test_px4s_defaults_return_home_on_rc_loss_at_its_own_layer_and_ignore_gcs_loss():
    rc, gcs = check_rc_lost(facts(), LAYER), check_gcs_lost(facts(), LAYER)
    assert rc.ok and "after COM_RC_LOSS_T 0.5 s without RC: Hold 5 s (COM_FAIL_ACT_T), then NAV_RCL_ACT 2" in rc.found
    assert "home at RTL_RETURN_ALT 130 m (its own layer)" in rc.found and "steering ends" in rc.found
    assert gcs.ok and gcs.found.startswith("NAV_DLL_ACT 0: no GCS-loss failsafe")


def test_return_at_another_altitude_is_a_no_go_naming_the_layers():
    rc = check_rc_lost(facts(RTL_RETURN_ALT=60.0), LAYER)
    assert not rc.ok and "RTL_RETURN_ALT 60 m is not this aircraft's layer (130 m)" in rc.found


@pytest.mark.parametrize("act, words", [(3, "Land"), (5, "Terminate"), (6, "Disarm")])
def test_land_terminate_disarm_are_no_gos_on_either_link(act, words):
    rc = check_rc_lost(facts(NAV_RCL_ACT=act), LAYER)
    gcs = check_gcs_lost(facts(NAV_DLL_ACT=act), LAYER)
    for c, name in ((rc, "NAV_RCL_ACT"), (gcs, "NAV_DLL_ACT")):
        assert not c.ok and f"{name} {act}, {words}" in c.found and "comes down" in c.found


def test_hold_circles_where_it_is():
    gcs = check_gcs_lost(facts(NAV_DLL_ACT=1, COM_DL_LOSS_T=7), LAYER)
    assert gcs.ok and "after COM_DL_LOSS_T 7 s without a GCS heartbeat" in gcs.found
    assert "NAV_DLL_ACT 1, Hold (circles where it is)" in gcs.found and "NAV_LOITER_RAD 80 m" in gcs.found


def test_offboard_exception_bit_keeps_the_agent_steering_whatever_the_action():
    rc = check_rc_lost(facts(NAV_RCL_ACT=5, COM_RCL_EXCEPT=4), LAYER)
    gcs = check_gcs_lost(facts(NAV_DLL_ACT=6, COM_DLL_EXCEPT=6), LAYER)
    assert rc.ok and "COM_RCL_EXCEPT 4 (bit 2): OFFBOARD ignores the loss" in rc.found
    assert gcs.ok and "COM_DLL_EXCEPT 6 (bit 2)" in gcs.found
    # bit 1 (the auto modes) alone does not except OFFBOARD
    assert not check_rc_lost(facts(NAV_RCL_ACT=5, COM_RCL_EXCEPT=2), LAYER).ok


def test_stick_input_disabled_raises_no_rc_failsafe():
    rc = check_rc_lost(facts(NAV_RCL_ACT=5, COM_RC_IN_MODE=4), LAYER)
    assert rc.ok and "COM_RC_IN_MODE 4 (stick input disabled): no RC-loss failsafe" in rc.found


def test_unread_parameters_are_a_no_go_naming_them():
    rc = check_rc_lost(facts(NAV_RCL_ACT=None), LAYER)
    gcs = check_gcs_lost(facts(COM_DLL_EXCEPT=None), LAYER)
    assert not rc.ok and "NAV_RCL_ACT/COM_RC_LOSS_T/COM_RCL_EXCEPT" in rc.found
    assert not gcs.ok and "NAV_DLL_ACT/COM_DL_LOSS_T/COM_DLL_EXCEPT" in gcs.found
