"""The px4 profile of the vehicle (docs/reference/px4.md), one test per cited behaviour: the
custom-mode encoding, the mask rules, OFFBOARD's proof of life, the offboard-loss fallback,
PX4's command table and arming, PX4's parameters and their wire encoding."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from vehicles.endpoint.commands import VehicleCommand
from vehicles.mavlink_profile import BANK_SETPOINT_MASK, FULL_ATTITUDE_MASK, TURN_RATE_SETPOINT_MASK
from vehicles.mavlink_profile import mavlink as M
from vehicles.px4 import facts, handlers, offboard
from vehicles.px4.endpoint import Px4Endpoint
from vehicles.px4.params import float_bits_of_int, int_of_float_bits
from vehicles.registry import make_backend

from ..link.conftest import ORIGIN, make_initial

ATT_THRUST_MASK = FULL_ATTITUDE_MASK & ~M.ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE  # 7: q and thrust used
RATES_MASK = M.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE | M.ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE  # 192


@pytest.fixture
def px4():
    v = Px4Endpoint(
        make_backend("mock", make_initial(), roll_rate_dps=90.0),
        system_id=7,
        urls=["udpin:127.0.0.1:0"],
        home=(ORIGIN.lat_deg, ORIGIN.lon_deg, ORIGIN.alt_m),
    )
    yield v
    v.close()


def fly(v, seconds: float, setpoint=None, hz: float = 10.0) -> None:
    """Advance the vehicle's simulated time step by step, as its loop does, sending ``setpoint``
    (``(mask, q, thrust)``) at ``hz`` meanwhile."""
    every = max(1, round(1.0 / (hz * v.dt_s)))
    for i in range(round(seconds / v.dt_s)):
        if setpoint is not None and i % every == 0:
            v.offboard_setpoint((7, 191), *setpoint)
        v._nav.step(v._mode, v._sim_s, v._read_state, v.params, v._bank_limits)
        v.backend.step(v.dt_s)
        v._sim_s += v.dt_s
        v._state_cache = None
        v._check_setpoint_timeout()
        v._check_failsafes()
        v._check_fence()


def command(v, cmd: int, *params: float) -> int:
    p = (tuple(params) + (0.0,) * 4)[:4]
    return handlers.run(v, v.links[0], VehicleCommand(cmd, p, 0, 0, 0, 0, 0)).result


def set_mode(v, name: str) -> int:
    main, sub = facts.split_custom_mode(facts.MODES[name])
    return command(v, M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, main, sub)


def level_q(roll=0.0, pitch=0.0):
    cr, sr, cp, sp = math.cos(roll / 2), math.sin(roll / 2), math.cos(pitch / 2), math.sin(pitch / 2)
    return [cr * cp, sr * cp, cr * sp, -sr * sp]


def test_custom_mode_encoding_main_mode_in_byte_2_sub_mode_in_byte_3():
    # px4_custom_mode.h: union {uint16 reserved; uint8 main_mode; uint8 sub_mode}
    assert facts.MODES["OFFBOARD"] == 6 << 16 == 393216
    assert facts.MODES["AUTO.LOITER"] == (4 << 16) | (3 << 24)
    assert facts.MODES["AUTO.RTL"] == (4 << 16) | (5 << 24)
    assert all(facts.split_custom_mode(v) == facts.split_custom_mode(facts.custom_mode(*facts.split_custom_mode(v)))
               for v in facts.MODES.values())  # fmt: skip


@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
def test_heartbeat_is_px4_autopilot_12_with_the_custom_mode(px4):
    (hb,) = px4._heartbeat(px4.links[0], 0.0)
    assert hb.autopilot == M.MAV_AUTOPILOT_PX4 == 12 and hb.type == M.MAV_TYPE_FIXED_WING
    assert hb.custom_mode == facts.MODES["STABILIZED"] and hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED


@pytest.mark.parametrize(
    "mask, kind",
    [
        (BANK_SETPOINT_MASK, offboard.IGNORED),  # 198: ArduPlane's roll-only mask is nothing to PX4
        (TURN_RATE_SETPOINT_MASK, offboard.IGNORED),  # 195: attitude and roll rate ignored
        (FULL_ATTITUDE_MASK, offboard.ATTITUDE),  # 71
        (ATT_THRUST_MASK, offboard.ATTITUDE),
        (RATES_MASK, offboard.BODY_RATE),  # attitude ignored, all rates used
    ],
)
def test_mask_rules(mask, kind):
    assert offboard.setpoint_kind(mask) == kind


@given(st.integers(0, 255))
def test_a_mask_is_a_setpoint_exactly_when_attitude_or_both_roll_and_pitch_rates_are_used(mask):
    attitude = not mask & 128
    rates = not mask & 1 and not mask & 2
    assert (offboard.setpoint_kind(mask) != offboard.IGNORED) == (attitude or rates)


def test_throttle_ignored_means_zero_thrust():
    assert offboard.thrust_of(FULL_ATTITUDE_MASK, 0.7) == 0.0
    assert offboard.thrust_of(ATT_THRUST_MASK, 0.7) == 0.7
    assert offboard.thrust_of(ATT_THRUST_MASK, 3.0) == 1.0


@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
def test_offboard_is_refused_without_proof_of_life_and_entered_after_it(px4):
    px4.set_armed(True)
    assert set_mode(px4, "OFFBOARD") == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert px4.mode_name == "STABILIZED"
    fly(px4, 1.0, (BANK_SETPOINT_MASK, level_q(0.3), 0.6))  # ArduPlane's mask: no proof of life
    assert set_mode(px4, "OFFBOARD") == M.MAV_RESULT_TEMPORARILY_REJECTED
    fly(px4, 1.0, (ATT_THRUST_MASK, level_q(), 0.6), hz=2.0)  # 2 Hz for 1 s of attitude + thrust
    assert set_mode(px4, "OFFBOARD") == M.MAV_RESULT_ACCEPTED
    assert px4.mode_name == "OFFBOARD" and px4.px4_mode == 6 << 16


@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
def test_offboard_flies_the_roll_clamped_to_fw_r_lim(px4):
    px4.set_armed(True)
    fly(px4, 1.0, (ATT_THRUST_MASK, level_q(), 0.6))
    assert set_mode(px4, "OFFBOARD") == M.MAV_RESULT_ACCEPTED
    fly(px4, 2.0, (ATT_THRUST_MASK, level_q(math.radians(-60)), 0.6))  # 60 deg left
    assert px4.guided.roll_rad == pytest.approx(-math.radians(35.0))  # the airframe's left limit
    px4.params.set("FW_R_LIM", 35.0)
    px4.apply_param("FW_R_LIM")
    fly(px4, 1.0, (ATT_THRUST_MASK, level_q(math.radians(20)), 0.6))  # right is the damaged 12 deg
    assert px4.guided.roll_rad == pytest.approx(math.radians(12.0))


@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
def test_without_thrust_the_aircraft_sinks(px4):
    px4.set_armed(True)
    fly(px4, 1.0, (ATT_THRUST_MASK, level_q(), 0.6))
    set_mode(px4, "OFFBOARD")
    alt0 = px4._state.alt_m
    fly(px4, 5.0, (FULL_ATTITUDE_MASK, level_q(), 0.6))  # 71: thrust ignored -> 0
    assert px4._state.alt_m < alt0 - 5.0
    fly(px4, 5.0, (ATT_THRUST_MASK, level_q(), 0.6))  # trim thrust, level: height held
    alt1 = px4._state.alt_m
    fly(px4, 5.0, (ATT_THRUST_MASK, level_q(), 0.6))
    assert abs(px4._state.alt_m - alt1) < 2.0


@pytest.mark.parametrize(
    "action, mode", [(0, "POSCTL"), (1, "ALTCTL"), (2, "STABILIZED"), (3, "AUTO.RTL"), (5, "AUTO.LOITER")]
)
@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
def test_loss_of_setpoints_for_com_of_loss_t_takes_the_com_obl_rc_act_mode(px4, action, mode):
    assert px4.params.set("COM_OBL_RC_ACT", action) is None
    assert px4.params.set("COM_OF_LOSS_T", 2.0) is None
    px4.set_armed(True)
    fly(px4, 1.0, (ATT_THRUST_MASK, level_q(), 0.6))
    set_mode(px4, "OFFBOARD")
    fly(px4, 1.8)  # the last setpoint came at 0.9 s
    assert px4.mode_name == "OFFBOARD"  # < COM_OF_LOSS_T ago
    fly(px4, 0.3)
    assert px4.mode_name == mode and px4.counters["offboard_losses"] == 1


@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
def test_setpoints_with_attitude_ignored_are_no_proof_of_life_in_offboard(px4):
    px4.params.set("COM_OBL_RC_ACT", 5)
    px4.set_armed(True)
    fly(px4, 1.0, (ATT_THRUST_MASK, level_q(), 0.6))
    set_mode(px4, "OFFBOARD")
    fly(px4, 2.0, (BANK_SETPOINT_MASK, level_q(0.3), 0.6), hz=20.0)  # the ArduPlane agent's stream
    assert px4.mode_name == "AUTO.LOITER"


@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
def test_com_obl_rc_act_land_terminate_disarm_are_refused(px4):
    for value in (4, 6, 7):
        assert "not emulated" in px4.params.set("COM_OBL_RC_ACT", value)


@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
@pytest.mark.parametrize("cmd", [43000, 43001, 43002, M.MAV_CMD_DO_REPOSITION, M.MAV_CMD_DO_CHANGE_SPEED])
def test_ardupilot_guided_commands_are_unsupported(px4, cmd):
    px4.set_armed(True)
    fly(px4, 1.0, (ATT_THRUST_MASK, level_q(), 0.6))
    set_mode(px4, "OFFBOARD")
    assert command(px4, cmd, 0, 20.0) == M.MAV_RESULT_UNSUPPORTED


@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
def test_arming_in_offboard_needs_the_offboard_signal_and_disarm_in_flight_is_denied(px4):
    fly(px4, 1.0, (ATT_THRUST_MASK, level_q(), 0.6))
    assert set_mode(px4, "OFFBOARD") == M.MAV_RESULT_ACCEPTED  # disarmed: the fallback waits for no one
    px4._px4_mode = facts.OFFBOARD
    fly(px4, 0.0)
    px4.proof.last_s = -math.inf  # the signal is gone
    assert command(px4, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_TEMPORARILY_REJECTED
    px4.proof.seen(px4.sim_s)
    assert command(px4, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED and px4.armed
    assert command(px4, M.MAV_CMD_COMPONENT_ARM_DISARM, 0) == M.MAV_RESULT_TEMPORARILY_REJECTED and px4.armed
    assert command(px4, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196) == M.MAV_RESULT_ACCEPTED and not px4.armed


@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
def test_px4_parameters_and_their_defaults(px4):
    p = px4.params
    assert p["COM_OF_LOSS_T"] == 1.0 and p["COM_OBL_RC_ACT"] == 0  # commander_params.c defaults
    assert p["FW_AIRSPD_TRIM"] == 20.0 and p["FW_AIRSPD_MIN"] == 10.0 and p["FW_AIRSPD_MAX"] == 30.0
    assert p["FW_R_LIM"] == 35.0  # the airframe's larger physical limit, within PX4's 35..65
    assert not any(name.startswith(("CN_", "SR", "FS_", "FENCE_", "AIRSPEED_")) for name in p.order)
    assert set(facts.AGENT_READS) <= set(p.order)


@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
def test_int32_parameters_go_bytewise_on_the_wire(px4):
    msg = px4.params.value_message("COM_OBL_RC_ACT")
    px4.params.set("COM_OBL_RC_ACT", 5)
    msg = px4.params.value_message("COM_OBL_RC_ACT")
    assert msg.param_type == M.MAV_PARAM_TYPE_INT32 and int_of_float_bits(msg.param_value) == 5
    assert px4.params.from_wire("COM_OBL_RC_ACT", float_bits_of_int(3)) == 3.0
    assert px4.params.value_message("COM_OF_LOSS_T").param_value == 1.0


@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
def test_rtl_and_loiter_commands_use_px4_modes(px4):
    assert command(px4, M.MAV_CMD_NAV_RETURN_TO_LAUNCH) == M.MAV_RESULT_ACCEPTED
    assert px4.mode_name == "AUTO.RTL"
    assert set_mode(px4, "AUTO.LOITER") == M.MAV_RESULT_ACCEPTED and px4.loitering


@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
def test_geofence_max_distance_returns_home_with_gf_action_3(px4):
    assert px4.params.set_many({"GF_MAX_HOR_DIST": 30.0, "GF_ACTION": 3}) is None
    px4.set_armed(True)
    fly(px4, 3.0)  # 20 m/s straight on from home
    assert px4.mode_name == "AUTO.RTL" and px4.counters["fence_breaches"] == 1


def test_scenario_fence_maps_onto_px4_geofence():
    import mission.scenario
    from mission.scenario import load_scenario
    from vehicles.px4.scenario import scenario_params

    sc = load_scenario(mission.scenario.__file__.replace("__init__.py", "builtin.toml"))
    p = scenario_params(sc, 1)
    assert p["GF_MAX_HOR_DIST"] == 2500.0 and p["GF_MAX_VER_DIST"] == 400.0 and p["GF_ACTION"] == 3.0
    assert p["RTL_RETURN_ALT"] == sc.vehicle(1).altitude_m and p["COM_OBL_RC_ACT"] == 3.0  # fs_long_action "rtl"


@pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
def test_a_nan_in_an_unused_parameter_is_unused(px4):
    # MAVSDK fills the parameters a command does not use with NaN for PX4.
    assert command(px4, M.MAV_CMD_COMPONENT_ARM_DISARM, 1, math.nan) == M.MAV_RESULT_ACCEPTED and px4.armed
    main, _ = facts.split_custom_mode(facts.MODES["AUTO.LOITER"])
    assert command(px4, M.MAV_CMD_DO_SET_MODE, 1, main, 3, math.nan) == M.MAV_RESULT_ACCEPTED
    assert command(px4, M.MAV_CMD_DO_SET_MODE, 1, math.nan) == M.MAV_RESULT_DENIED
