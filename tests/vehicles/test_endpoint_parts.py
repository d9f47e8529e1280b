"""The endpoint's parts without sockets: telemetry encoders, mode/arm results, parameters, streams."""

import math

import pytest

from vehicles.backend import BackendState
from vehicles.endpoint import modes, telemetry
from vehicles.endpoint.params import ParamStore, param_specs
from vehicles.endpoint.streams import LinkStreams
from vehicles.mavlink_profile import FORCE_DISARM_MAGIC, MODES
from vehicles.mavlink_profile import mavlink as M

STATE = BackendState(
    time_s=12.5,
    lat_deg=47.3977421,
    lon_deg=8.5455941,
    alt_m=588.25,
    roll_rad=-0.3,
    pitch_rad=0.02,
    yaw_rad=-math.pi / 2,  # heading west
    rollspeed_radps=0.01,
    pitchspeed_radps=0.0,
    yawspeed_radps=-0.2,
    airspeed_mps=20.0,
    groundspeed_mps=21.0,
    vn_mps=1.5,
    ve_mps=-20.9,
    vd_mps=-0.4,
    climb_mps=0.4,
    throttle_pct=55.0,
)
HOME = (47.397742, 8.545594, 488.0)


def snap(**kw) -> telemetry.Snapshot:
    return telemetry.Snapshot(**{"state": STATE, "sim_s": 12.5, "armed": True, "home": HOME, "system_id": 7,
                                 "boot_unix_s": 1.7e9, **kw})  # fmt: skip


def roundtrip(msg):
    """Pack and decode with pymavlink: what a ground station would read."""
    codec = M.MAVLink(None, srcSystem=7, srcComponent=1)
    return codec.decode(bytearray(msg.pack(codec)))


def test_global_position_int_in_mavlink_units():
    m = roundtrip(telemetry.global_position_int(snap()))
    assert (m.lat, m.lon) == (473977421, 85455941)
    assert m.alt == 588250 and m.relative_alt == 100250  # mm, relative to home
    assert (m.vx, m.vy, m.vz) == (150, -2090, -40)
    assert m.hdg == 27000 and m.time_boot_ms == 12500


def test_vfr_hud_throttle_is_zero_when_disarmed_and_heading_in_degrees():
    assert roundtrip(telemetry.vfr_hud(snap())).throttle == 55
    hud = roundtrip(telemetry.vfr_hud(snap(armed=False)))
    assert hud.throttle == 0 and hud.heading == 270


def test_sys_status_geofence_bit_tells_the_truth():
    """AC_Fence sys_status_present/enabled/failed: healthy whenever nothing is breached."""
    plain = roundtrip(telemetry.sys_status(snap()))
    assert not plain.onboard_control_sensors_present & M.MAV_SYS_STATUS_GEOFENCE  # no limit named: not present
    assert plain.onboard_control_sensors_health & M.MAV_SYS_STATUS_GEOFENCE  # ... and healthy all the same
    off = roundtrip(telemetry.sys_status(snap(fence=telemetry.FenceView(present=True))))
    assert off.onboard_control_sensors_present & M.MAV_SYS_STATUS_GEOFENCE
    assert not off.onboard_control_sensors_enabled & M.MAV_SYS_STATUS_GEOFENCE
    assert off.onboard_control_sensors_health & M.MAV_SYS_STATUS_GEOFENCE
    on = roundtrip(telemetry.sys_status(snap(fence=telemetry.FenceView(present=True, enabled=True))))
    assert on.onboard_control_sensors_health & M.MAV_SYS_STATUS_GEOFENCE  # enabled and healthy
    breached = roundtrip(
        telemetry.sys_status(snap(fence=telemetry.FenceView(present=True, enabled=True, breached=True)))
    )
    assert breached.onboard_control_sensors_enabled & M.MAV_SYS_STATUS_GEOFENCE
    assert not breached.onboard_control_sensors_health & M.MAV_SYS_STATUS_GEOFENCE


def test_encode_knows_its_messages_and_refuses_others():
    assert roundtrip(telemetry.encode(M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, snap())).uid == 7
    with pytest.raises(KeyError):
        telemetry.encode(M.MAVLINK_MSG_ID_SCALED_IMU, snap())


def test_heartbeat_flags_per_mode():
    assert modes.base_mode(modes.MANUAL, False) & M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
    guided = modes.base_mode(modes.GUIDED, True)
    assert guided & M.MAV_MODE_FLAG_GUIDED_ENABLED and guided & M.MAV_MODE_FLAG_SAFETY_ARMED
    hb = roundtrip(telemetry.heartbeat(modes.RTL, True, modes.base_mode(modes.RTL, True)))
    assert (hb.type, hb.custom_mode, hb.system_status) == (M.MAV_TYPE_FIXED_WING, 11, M.MAV_STATE_ACTIVE)


@pytest.mark.parametrize(
    "base, custom, result",
    [
        (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 15, M.MAV_RESULT_ACCEPTED),
        (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 7, M.MAV_RESULT_FAILED),
        (0, 15, M.MAV_RESULT_DENIED),
        (math.nan, 15, M.MAV_RESULT_DENIED),
        (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, math.inf, M.MAV_RESULT_DENIED),
        (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 15.5, M.MAV_RESULT_DENIED),
    ],
)
def test_set_mode_results(base, custom, result):
    assert modes.set_mode_result(base, custom) == result


def test_arm_disarm_results():
    assert modes.arm_disarm_result(1.0, 0.0, False) == (M.MAV_RESULT_ACCEPTED, True)
    assert modes.arm_disarm_result(0.0, 0.0, True) == (M.MAV_RESULT_FAILED, None)  # flying: needs force
    assert modes.arm_disarm_result(0.0, FORCE_DISARM_MAGIC, True) == (M.MAV_RESULT_ACCEPTED, False)
    assert modes.arm_disarm_result(math.nan, 0.0, False) == (M.MAV_RESULT_UNSUPPORTED, None)


def store() -> ParamStore:
    values = {p.name: p.minimum for p in param_specs(1)}
    values.update(SYSID_THISMAV=7, CN_ROLL_LFT_DEG=35, CN_ROLL_RGT_DEG=12, AIRSPEED_MIN=10, AIRSPEED_MAX=30)
    values.update(AIRSPEED_CRUISE=20, WP_LOITER_RAD=60)
    return ParamStore(param_specs(1), values)


def test_param_store_refuses_out_of_bounds_non_finite_and_read_only():
    p = store()
    assert p.set("WP_LOITER_RAD", 80.0) is None and p["WP_LOITER_RAD"] == 80.0
    for bad in (math.nan, math.inf, -1e9, 1e9):
        assert "not in [-32767, 32767]" in p.set("WP_LOITER_RAD", bad)
    assert p["WP_LOITER_RAD"] == 80.0
    assert "read-only" in p.set("SYSID_THISMAV", 9)
    assert p.set("SR0_POSITION", 4.4) is None and p["SR0_POSITION"] == 4.0  # integer type rounds


def test_streams_keep_phase_and_cap_the_rate():
    s = LinkStreams()
    s.set_interval(M.MAVLINK_MSG_ID_ATTITUDE, 1e-6, 0.0)  # asks for 1 MHz
    assert s.interval_s(M.MAVLINK_MSG_ID_ATTITUDE) == pytest.approx(1 / 50)
    due = s.take_due(0.0, 0.0, held=False)
    assert M.MAVLINK_MSG_ID_ATTITUDE in due
    assert M.MAVLINK_MSG_ID_ATTITUDE not in s.take_due(0.01, 0.0, held=False)
    assert M.MAVLINK_MSG_ID_ATTITUDE in s.take_due(0.02, 0.0, held=False)
    assert MODES["GUIDED"] == modes.GUIDED


def test_streams_of_commensurate_rates_go_out_on_the_same_steps():
    # Arrange: the agent's 20 Hz position and attitude with the 10 Hz and 1 Hz defaults, on the
    # 50 Hz physics clock (a sum of steps, as the endpoint keeps it), started after the hold
    s = LinkStreams()
    for msgid in (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, M.MAVLINK_MSG_ID_ATTITUDE):
        s.set_interval(msgid, 0.05, 0.0)
    s.release_hold(0.0)
    sim_s, sends = 0.0, []
    # Act: 100 simulated seconds
    for _ in range(5000):
        sim_s += 0.02
        due = s.take_due(sim_s, 0.0, held=False)
        if due:
            sends.append(set(due))
    # Assert: 20 datagrams a second, each with the 20 Hz pair; every stream at its own rate
    assert len(sends) == pytest.approx(2000, abs=2)
    assert all({M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, M.MAVLINK_MSG_ID_ATTITUDE} <= due for due in sends[1:])
    count = {m: sum(m in due for due in sends) for m in (M.MAVLINK_MSG_ID_VFR_HUD, M.MAVLINK_MSG_ID_SYSTEM_TIME)}
    assert count[M.MAVLINK_MSG_ID_VFR_HUD] == pytest.approx(1000, abs=2)
    assert count[M.MAVLINK_MSG_ID_SYSTEM_TIME] == pytest.approx(100, abs=2)
