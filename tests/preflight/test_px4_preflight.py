"""`mission preflight`'s checks against a px4 vehicle (real endpoint, mock physics, signed UDP):
PX4 is accepted with its own parameter names, and the agent-lost line states COM_OBL_RC_ACT's
outcome: Hold is a go, Position mode (PX4's default: straight on) a no-go; the RC-lost and
GCS-lost lines state NAV_RCL_ACT's and NAV_DLL_ACT's outcome in OFFBOARD."""

import pytest

import mission.scenario
from mission.cli.vehicle import safety_params
from mission.preflight.run import go, preflight
from mission.scenario import load_scenario
from vehicles.mavlink_io import signing_key
from vehicles.px4.endpoint import Px4Endpoint
from vehicles.registry import make_backend
from vehicles.scenario_init import initial_state

pytestmark = pytest.mark.integration
SCENARIO = load_scenario(mission.scenario.__file__.replace("__init__.py", "builtin.toml"))
ID = 3
KEY = signing_key("px4 preflight passphrase")


def px4_vehicle(**params):
    origin = SCENARIO.world.origin
    return Px4Endpoint(
        make_backend("mock", initial_state(SCENARIO, ID)),
        system_id=ID,
        urls=["udpin:127.0.0.1:0"],
        home=(origin.lat_deg, origin.lon_deg, origin.alt_m),
        signing_key=KEY,
        initial_params={**safety_params(SCENARIO, ID, "px4"), **params},
    ).start()


def checks_of(vehicle) -> dict:
    url = "udpout:127.0.0.1:" + vehicle.addresses[0].rsplit(":", 1)[1]
    return {c.item: c for c in preflight(SCENARIO, ID, url, key=KEY, heartbeat_timeout_s=5.0)}


def test_a_px4_with_hold_on_offboard_loss_is_a_go():
    v = px4_vehicle(COM_OBL_RC_ACT=5.0)
    try:
        checks = checks_of(v)
    finally:
        v.stop()
    assert go(list(checks.values())), [c.line() for c in checks.values() if not c.ok]
    assert "PX4 1.15.0" in checks["firmware"].found and "FW_R_LIM" in checks["roll limit"].found
    assert "COM_OBL_RC_ACT 5, Hold" in checks["agent lost"].found
    assert "not enforced" in checks["fence"].found  # the scenario's fence_alt_min


def test_px4s_default_position_mode_fallback_is_a_no_go():
    v = px4_vehicle(COM_OBL_RC_ACT=0.0)  # PX4's default (the scenario's "rtl" would make it 3)
    try:
        checks = checks_of(v)
    finally:
        v.stop()
    lost = checks["agent lost"]
    assert not lost.ok and "COM_OBL_RC_ACT 0, Position mode" in lost.found and "flies away" in lost.found


def test_link_loss_lines_read_px4s_own_parameters():
    # PX4's defaults: RC loss -> Return (the scenario puts RTL_RETURN_ALT on this aircraft's layer);
    # GCS loss -> Hold here instead of PX4's "disabled"
    v = px4_vehicle(COM_OBL_RC_ACT=5.0, NAV_DLL_ACT=1.0, COM_DL_LOSS_T=7.0)
    try:
        checks = checks_of(v)
    finally:
        v.stop()
    rc, gcs = checks["RC lost"], checks["GCS lost"]
    layer = SCENARIO.vehicle(ID).altitude_m
    assert rc.ok and "after COM_RC_LOSS_T 0.5 s without RC: Hold 5 s (COM_FAIL_ACT_T), then NAV_RCL_ACT 2" in rc.found
    assert f"home at RTL_RETURN_ALT {layer:g} m (its own layer)" in rc.found
    assert gcs.ok and "COM_DL_LOSS_T 7 s" in gcs.found and "NAV_DLL_ACT 1, Hold" in gcs.found


def test_return_off_its_layer_is_a_no_go_unless_offboard_ignores_the_loss():
    v = px4_vehicle(COM_OBL_RC_ACT=5.0, RTL_RETURN_ALT=60.0, COM_RCL_EXCEPT=4.0, NAV_DLL_ACT=2.0)
    try:
        checks = checks_of(v)
    finally:
        v.stop()
    rc, gcs = checks["RC lost"], checks["GCS lost"]
    assert rc.ok and "COM_RCL_EXCEPT 4 (bit 2): OFFBOARD ignores the loss" in rc.found
    assert not gcs.ok and "RTL_RETURN_ALT 60 m is not this aircraft's layer" in gcs.found
    assert not go(list(checks.values()))
