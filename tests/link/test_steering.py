"""Setpoints, streams and the timeout, measured through the link with vehicle time stamps."""

import math

import numpy as np
import pytest

from mission.link import EnuFrame
from vehicles.limits import G_MPS2
from vehicles.mavlink_profile import mavlink as M

from .conftest import BACKENDS, LEFT_DEG, ORIGIN, PROFILES, RIGHT_DEG, make_initial, port_of

# a vehicle endpoint and a link over real UDP sockets on loopback, on the wall clock
pytestmark = pytest.mark.integration

SPEED = PROFILES["mock"].speed_mps  # the mock-only tests below


def steer(link, seconds, send):
    """Send a setpoint on every new telemetry sample for ``seconds`` of vehicle time; return the states."""
    states = [link.wait_state()]
    while states[-1].time_s - states[0].time_s < seconds:
        send()
        states.append(link.wait_state(newer_than_s=states[-1].time_s))
    return states


def measured_turn_rate(states) -> float:
    """Median of d(gamma)/dt between samples: robust to a sample delayed by a loaded machine."""
    t = np.array([s.time_s for s in states])
    gamma = np.unwrap([s.gamma_rad for s in states])
    ok = np.diff(t) > 0
    return float(np.median((np.diff(gamma) / np.where(ok, np.diff(t), 1.0))[ok]))


def stream_period(states) -> float:
    """Mean sample spacing in vehicle time. The vehicle keeps each stream's phase, so a late
    send is followed by an early one; only a dropped send (a stalled loop) lengthens it."""
    t = [s.time_s for s in states]
    return (t[-1] - t[0]) / (len(t) - 1)


def airspeed(states) -> float:
    """Median true airspeed (the c172x's varies by a few tenths in a turn; the mock's does not)."""
    return float(np.median([s.airspeed_mps for s in states]))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("bank_deg", [-25.0, -10.0, 8.0])
def test_commanded_bank_gives_g_tan_phi_over_v(guided_link, profile, bank_deg):
    bank = math.radians(bank_deg)
    steer(guided_link, profile.roll_in_s, lambda: guided_link.send_bank(bank))
    states = steer(guided_link, profile.measure_s, lambda: guided_link.send_bank(bank))
    expected = -G_MPS2 * math.tan(bank) / airspeed(states)
    assert measured_turn_rate(states) == pytest.approx(expected, rel=0.03)
    assert np.median([s.turn_rate_radps for s in states]) == pytest.approx(expected, rel=0.03)
    assert states[-1].bank_rad == pytest.approx(bank, abs=profile.bank_tol_rad)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("bank_deg, limit_deg", [(-70.0, -LEFT_DEG), (70.0, RIGHT_DEG)])
def test_bank_beyond_the_physical_limit_is_clipped_on_each_side(guided_link, profile, bank_deg, limit_deg):
    steer(guided_link, profile.roll_in_s, lambda: guided_link.send_bank(math.radians(bank_deg)))
    states = steer(guided_link, profile.measure_s, lambda: guided_link.send_bank(math.radians(bank_deg)))
    expected = -G_MPS2 * math.tan(math.radians(limit_deg)) / airspeed(states)
    assert measured_turn_rate(states) == pytest.approx(expected, rel=0.03)
    # the limit is physical: no sample beyond it (the c172x may overshoot a degree while rolling in)
    assert max(abs(s.bank_rad) for s in states) <= math.radians(abs(limit_deg)) + profile.bank_tol_rad


@pytest.mark.parametrize("backend", BACKENDS)
def test_turn_rate_command_converts_to_bank_and_the_body_rate_form_does_not_steer(vehicle, guided_link, profile, speed):
    u = 0.2  # rad/s, left: 22 deg of bank at the mock's 20 m/s, 34 deg at the c172x's 33 m/s
    steer(guided_link, profile.roll_in_s, lambda: guided_link.send_turn_rate(u, speed))
    via_bank = measured_turn_rate(steer(guided_link, profile.measure_s, lambda: guided_link.send_turn_rate(u, speed)))
    assert via_bank == pytest.approx(u, rel=0.03)
    # ArduPlane never reads body rates (GCS_MAVLink_Plane.cpp handle_set_attitude_target): a
    # yaw-rate-only setpoint (mask 195) forces no roll, steers nothing and is no proof of life.
    applied = vehicle.counters["setpoints_applied"]
    steer(guided_link, 1.0, lambda: guided_link.send_yaw_rate(-u))
    assert vehicle.counters["setpoints_applied"] == applied
    assert vehicle.counters["setpoints_not_steering"] > 0
    assert measured_turn_rate(steer(guided_link, 1.0, lambda: guided_link.send_yaw_rate(-u))) > 0  # still left


@pytest.mark.parametrize("backend", BACKENDS)
def test_full_attitude_form_is_accepted_too(vehicle, link_factory, profile, speed):
    link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}", full_attitude=True)
    link.connect(5.0)
    link.prepare_guided(speed, 100.0)
    bank = math.radians(-20)
    steer(link, profile.roll_in_s, lambda: link.send_bank(bank))
    states = steer(link, profile.measure_s, lambda: link.send_bank(bank))
    assert measured_turn_rate(states) == pytest.approx(-G_MPS2 * math.tan(bank) / airspeed(states), rel=0.03)


@pytest.mark.parametrize("backend", BACKENDS)
def test_setpoints_outside_guided_are_ignored_and_said_so(vehicle, link, profile):
    steer(link, 1.0, lambda: link.send_bank(math.radians(-25)))
    assert abs(link.wait_state().turn_rate_radps) < profile.level_rate_tol_radps  # FBWA holds the wings level
    assert vehicle.counters["setpoints_outside_guided"] > 0
    assert "not GUIDED" in link.wait_statustext("Attitude target ignored")


@pytest.mark.parametrize("backend", BACKENDS)
def test_three_seconds_without_setpoints_makes_it_loiter_and_say_so(vehicle, guided_link, profile):
    link = guided_link
    steer(link, 1.0, lambda: link.send_bank(0.0))
    last = link.wait_state()
    text = link.wait_statustext("loitering at GUIDED target", timeout_s=2.0)
    assert "3 s" in text
    state = link.wait_state()
    assert state.time_s - last.time_s >= 3.0 - 0.2
    assert vehicle.counters["setpoint_timeouts"] == 1
    assert vehicle.loitering and state.mode == "GUIDED"  # ArduPlane stays in GUIDED and circles
    # it now turns by itself, back to its GUIDED target: clockwise, WP_LOITER_RAD being positive
    # (ArduPlane commands.cpp set_guided_WP), on its damaged right side at up to 12 deg of bank
    turning = steer(link, max(5.0, profile.roll_in_s), lambda: None)
    assert measured_turn_rate(turning[-20:]) < -0.05


def test_default_streams_run_at_10_hz_of_vehicle_time(link):
    states = steer(link, 2.0, lambda: None)
    assert stream_period(states) == pytest.approx(0.1, abs=0.011)


def test_set_message_interval_changes_the_rate_and_zero_restores_it(link):
    link.set_message_interval(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 2.0)
    link.wait_state(newer_than_s=link.wait_state().time_s)  # first sample at the new rate
    states = steer(link, 2.5, lambda: None)
    assert stream_period(states) == pytest.approx(0.5, abs=0.021)
    reply = link.command_long(M.MAV_CMD_GET_MESSAGE_INTERVAL, (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,))
    assert reply == M.MAV_RESULT_ACCEPTED
    with link._cond:
        assert link._cond.wait_for(lambda: "MESSAGE_INTERVAL" in link._messages, timeout=2)
        assert link._messages["MESSAGE_INTERVAL"].interval_us == 500_000
    link.command_long(M.MAV_CMD_SET_MESSAGE_INTERVAL, (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 0))
    link.wait_state(newer_than_s=link.wait_state().time_s)
    states = steer(link, 1.0, lambda: None)
    assert stream_period(states) == pytest.approx(0.1, abs=0.011)


def test_request_data_stream_sets_the_group_rate_and_its_param(link):
    link._send(M.MAVLink_request_data_stream_message(7, 1, M.MAV_DATA_STREAM_POSITION, 4, 1))
    assert link.get_param("SR0_POSITION") == 4.0
    link.wait_state(newer_than_s=link.wait_state().time_s)
    states = steer(link, 2.0, lambda: None)
    assert stream_period(states) == pytest.approx(0.25, abs=0.021)


def test_telemetry_is_in_enu_about_the_scenario_origin(vehicle_factory, link_factory):
    endpoint = vehicle_factory(initial=make_initial(east=-400.0, north=150.0, up=100.0, yaw=math.pi))
    link = link_factory(f"udpout:127.0.0.1:{port_of(endpoint)}")
    link.connect(5.0)
    s = link.wait_state()
    east, north, up = s.position_enu_m
    assert east == pytest.approx(-400.0, abs=0.05)
    assert north == pytest.approx(150.0 - SPEED * s.time_s, abs=0.3)  # flying south since t = 0
    assert up == pytest.approx(100.0, abs=0.05)
    assert s.gamma_rad == pytest.approx(-math.pi / 2, abs=1e-4)
    assert s.velocity_enu_mps[1] == pytest.approx(-SPEED, abs=0.02)


def test_enu_frame_round_trip():
    frame = EnuFrame.from_origin(ORIGIN)
    lat, lon, alt = frame.to_geodetic(1234.5, -678.9, 55.0)
    np.testing.assert_allclose(frame.to_enu(lat, lon, alt), (1234.5, -678.9, 55.0), atol=1e-6)
