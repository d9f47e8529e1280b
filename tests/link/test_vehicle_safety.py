"""docs/guides/safety.md on the vehicle: no input crashes it, parameters keep their bounds, physical limits
stay, streams and connections are capped, steering has one owner, the fence (the failsafes:
test_vehicle_failsafes.py)."""

import math
import socket
import time

import pytest

from tests.waiting import wait_for
from vehicles.endpoint.params import param_specs
from vehicles.mavlink_profile import MAV_CMD_GUIDED_CHANGE_ALTITUDE, MAV_CMD_GUIDED_CHANGE_SPEED
from vehicles.mavlink_profile import mavlink as M

from .conftest import BACKENDS, LEFT_DEG, RIGHT_DEG, bank_limits_rad, make_initial, port_of
from .raw_station import RawStation

# a vehicle endpoint and a link over real UDP sockets on loopback, on the wall clock
pytestmark = pytest.mark.integration

NAN, INF = math.nan, math.inf
CUSTOM = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED


@pytest.fixture
def station(vehicle):
    s = RawStation(port_of(vehicle))
    s.hello()
    yield s
    s.close()


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize(
    "command, params",
    [
        (M.MAV_CMD_DO_SET_MODE, (NAN, 15)),
        (M.MAV_CMD_DO_SET_MODE, (CUSTOM, INF)),
        (M.MAV_CMD_SET_MESSAGE_INTERVAL, (NAN, 1000)),
        (M.MAV_CMD_SET_MESSAGE_INTERVAL, (M.MAVLINK_MSG_ID_ATTITUDE, -INF)),
        (M.MAV_CMD_GET_MESSAGE_INTERVAL, (INF,)),
        (M.MAV_CMD_REQUEST_MESSAGE, (NAN,)),
        (M.MAV_CMD_REQUEST_MESSAGE, (1e30,)),
        (M.MAV_CMD_DO_CHANGE_SPEED, (NAN, 20)),
        (M.MAV_CMD_DO_CHANGE_SPEED, (0, NAN)),
        (MAV_CMD_GUIDED_CHANGE_SPEED, (NAN, 20)),
        (MAV_CMD_GUIDED_CHANGE_SPEED, (0, INF)),
        (M.MAV_CMD_COMPONENT_ARM_DISARM, (NAN, 0)),
        (M.MAV_CMD_COMPONENT_ARM_DISARM, (1, NAN)),
    ],
)
def test_non_finite_command_parameters_are_denied_and_the_vehicle_keeps_serving(vehicle, station, command, params):
    assert station.command(command, *params) == M.MAV_RESULT_DENIED
    assert station.command(M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION) == M.MAV_RESULT_ACCEPTED
    assert vehicle.mode_name == "FBWA" and not vehicle.armed
    assert vehicle.stats()["handler_errors"] == 0


def test_guided_altitude_must_be_sane(vehicle, station):
    station.command(M.MAV_CMD_DO_SET_MODE, CUSTOM, 15)
    for z in (-1e6, -5.0, 2e4, NAN):
        station.send(
            M.MAVLink_command_int_message(
                7, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_CMD_GUIDED_CHANGE_ALTITUDE, 0, 0, 0, 0, 0, 0, 0, 0, z
            )
        )
        ack = station.wait_for(lambda m: m.get_type() == "COMMAND_ACK" and m.command == MAV_CMD_GUIDED_CHANGE_ALTITUDE)
        assert ack.result == M.MAV_RESULT_DENIED, z


def test_every_parameter_refuses_values_outside_its_bounds(vehicle, link):
    """Each parameter: below its minimum, above its maximum and NaN leave it unchanged, with a STATUSTEXT."""
    params = link.list_params()
    for spec in param_specs(1, LEFT_DEG, RIGHT_DEG):
        before = params[spec.name]
        span = max(1.0, spec.maximum - spec.minimum)
        for bad in (spec.minimum - 0.5 * span, spec.maximum + 0.5 * span, NAN):
            assert link.set_param(spec.name, bad) == pytest.approx(before), (spec.name, bad)
    assert vehicle.stats()["params_refused"] >= 3 * len(params)
    link.statustexts.clear()
    link.set_param("WP_LOITER_RAD", NAN)
    assert link.wait_statustext("WP_LOITER_RAD") == "WP_LOITER_RAD: nan not in [-32767, 32767]"


@pytest.mark.parametrize(
    "name, value, why",
    [
        ("AIRSPEED_MIN", 100.0, "AIRSPEED_MIN >= AIRSPEED_MAX"),
        ("AIRSPEED_MAX", 5.0, "AIRSPEED_MIN >= AIRSPEED_MAX"),
        ("AIRSPEED_CRUISE", 6.0, "AIRSPEED_CRUISE: cruise outside AIRSPEED_MIN..MAX"),
        ("FENCE_ALT_MIN", 100.0, "FENCE_ALT_MIN >= FENCE_ALT_MAX"),
        ("FENCE_TYPE", 16.0, "FENCE_TYPE: 16 not in [0, 15]"),
    ],
)
def test_cross_checks_refuse_with_the_reason(vehicle, link, name, value, why):
    before = link.get_param(name)
    assert link.set_param(name, value) == pytest.approx(before)
    assert why in link.wait_statustext(why)


@pytest.mark.parametrize("backend", BACKENDS)
def test_bank_limit_parameters_only_tighten_the_physical_limits(vehicle, link):
    physical = bank_limits_rad(vehicle)
    assert link.set_param("CN_ROLL_LFT_DEG", 70.0) == pytest.approx(LEFT_DEG)  # JSBSim used to exit here
    assert link.set_param("CN_ROLL_RGT_DEG", 89.0) == pytest.approx(RIGHT_DEG)
    assert bank_limits_rad(vehicle) == pytest.approx(physical)
    assert link.set_param("CN_ROLL_LFT_DEG", 30.0) == pytest.approx(30.0)
    assert bank_limits_rad(vehicle)[0] == pytest.approx(math.radians(30.0))
    assert link.set_param("CN_ROLL_LFT_DEG", LEFT_DEG + 0.5) == pytest.approx(30.0)
    # ArduPlane's one symmetric ROLL_LIMIT_DEG (0..90) tightens both sides; physics still clips.
    assert link.set_param("ROLL_LIMIT_DEG", 89.0) == pytest.approx(89.0)
    assert bank_limits_rad(vehicle) == pytest.approx((math.radians(30.0), physical[1]))
    assert link.set_param("ROLL_LIMIT_DEG", 10.0) == pytest.approx(10.0)
    assert bank_limits_rad(vehicle) == pytest.approx((math.radians(10.0), math.radians(10.0)))
    link.check()  # still alive and talking


def test_stream_rates_are_capped_at_50_hz(vehicle, link, station):
    assert station.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE, 1000) == M.MAV_RESULT_ACCEPTED
    assert station.command(M.MAV_CMD_GET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE) == M.MAV_RESULT_ACCEPTED
    reply = station.wait_for(lambda m: m.get_type() == "MESSAGE_INTERVAL")
    assert reply.interval_us == 20_000
    station.send(M.MAVLink_request_data_stream_message(7, 1, M.MAV_DATA_STREAM_POSITION, 65535, 1))
    wait_for(lambda: vehicle.params["SR0_POSITION"] == 50.0, 5.0, "SR0_POSITION = 50")
    assert link.get_param("SR0_POSITION") == 50.0


def test_tcpin_connections_are_capped_and_frameless_ones_lose_their_slot(vehicle_factory):
    from vehicles import mavlink_io

    vehicle = vehicle_factory(urls=["tcpin:127.0.0.1:0"])
    port = port_of(vehicle)
    n = mavlink_io.MAX_TCP_CLIENTS + 6
    idle = [socket.create_connection(("127.0.0.1", port), timeout=5.0) for _ in range(n)]

    def dealt_with() -> int:
        stats = vehicle.stats()
        return stats.get("link0_tcp_refused", 0) + stats.get("link0_tcp_no_frame", 0)

    try:
        # Beyond the cap refused; the others, with no valid frame within 2 s, lose their slots
        # (vehicles.transport.bounds.TCP_FIRST_FRAME_S).
        wait_for(lambda: dealt_with() == n, 10.0, "every idle TCP client refused or dropped")
        late = socket.create_connection(("127.0.0.1", port), timeout=2.0)
        idle.append(late)
        late.settimeout(3.0)
        assert late.recv(1024)  # the fresh client is served (heartbeats)
        assert len(vehicle.sockets()) <= mavlink_io.MAX_TCP_CLIENTS + 1  # + the listener
    finally:
        for s in idle:
            s.close()


def test_an_exception_in_a_handler_is_logged_and_the_vehicle_keeps_serving(vehicle, station, monkeypatch, caplog):
    def boom(self, link, msg, peer):
        raise RuntimeError("handler bug")

    from vehicles.endpoint import messages

    monkeypatch.setitem(messages.HANDLERS, "TIMESYNC", boom)
    station.send(M.MAVLink_timesync_message(0, 12345))
    wait_for(lambda: vehicle.stats()["handler_errors"] == 1, 5.0, "one handler error counted")
    assert station.command(M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION) == M.MAV_RESULT_ACCEPTED
    assert any("TIMESYNC" in r.getMessage() for r in caplog.records)


# --- steering ownership ---------------------------------------------------------------------
def test_the_first_controller_owns_guided_steering_until_silent(vehicle, guided_link, link_factory):
    other = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}", source_system=255, source_component=190)
    other.connect(5.0)
    for _ in range(3):
        guided_link.send_bank(math.radians(-10))
    wait_for(lambda: vehicle.counters["setpoints_applied"] >= 3, 5.0, "three setpoints applied")
    owner = vehicle.steering_owner
    assert owner is not None and owner[0] != 255
    assert other.get_param("CN_STEER_OWNER") == owner[0] * 256 + owner[1]  # readable before any command
    for _ in range(5):
        other.send_bank(math.radians(25))
    wait_for(lambda: vehicle.counters["setpoints_not_owner"] >= 5, 5.0, "five setpoints refused (not the owner)")
    assert "ignored" in other.wait_statustext("Steering owned by")
    # The owner goes silent: after 3 s (the setpoint timeout) another controller may steer.
    t0 = guided_link.wait_state().time_s
    guided_link.wait_state(newer_than_s=t0 + 3.2)
    applied = vehicle.counters["setpoints_applied"]
    other.send_bank(math.radians(5))
    wait_for(lambda: vehicle.counters["setpoints_applied"] == applied + 1, 5.0, "one more setpoint applied")
    assert vehicle.steering_owner == (255, 190)


# --- geofence ---------------------------------------------------------------------------------
FENCE = {"FENCE_ENABLE": 1, "FENCE_TYPE": 2, "FENCE_RADIUS": 200.0, "FENCE_ACTION": 1, "RTL_ALTITUDE": 100.0}


@pytest.mark.parametrize("backend", BACKENDS)
def test_leaving_the_circle_fence_makes_it_return_home(vehicle_factory, link_factory, speed, profile):
    vehicle = vehicle_factory(  # held until armed: nothing moves before the first SYS_STATUS is read
        initial=make_initial(east=150.0, north=0.0, yaw=math.pi / 2, speed_mps=speed),
        initial_params=FENCE,
        hold_until_armed=True,
    )
    link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}")
    link.connect(5.0)
    station = RawStation(port_of(vehicle))
    station.hello()
    status = station.wait_for(lambda m: m.get_type() == "SYS_STATUS")
    assert status.onboard_control_sensors_health & M.MAV_SYS_STATUS_GEOFENCE  # enabled, not breached
    link.prepare_guided(speed, 100.0)
    deadline = time.monotonic() + 60.0
    while vehicle.mode_name != "RTL":  # fly east, wings level, out of the 200 m circle
        assert time.monotonic() < deadline
        link.send_bank(0.0)
        link.wait_state()
    assert "Fence breach" in link.wait_statustext("Fence breach")
    assert link.wait_heartbeat(lambda hb: hb.custom_mode == 11).custom_mode == 11
    fence = station.wait_for(lambda m: m.get_type() == "FENCE_STATUS" and m.breach_status == 1)
    assert fence.breach_type == M.FENCE_BREACH_BOUNDARY and fence.breach_count >= 1
    status = station.wait_for(
        lambda m: m.get_type() == "SYS_STATUS" and not m.onboard_control_sensors_health & M.MAV_SYS_STATUS_GEOFENCE
    )
    assert status.onboard_control_sensors_enabled & M.MAV_SYS_STATUS_GEOFENCE
    station.close()


def test_no_fence_means_a_healthy_geofence_bit(vehicle, station):
    """AC_Fence sys_status_*: FENCE_TYPE (default 7) makes the fence present; off, it is not
    enabled; nothing breached, it is healthy (a clear health bit is MAVProxy's "fence breach")."""
    status = station.wait_for(lambda m: m.get_type() == "SYS_STATUS")
    assert status.onboard_control_sensors_present & M.MAV_SYS_STATUS_GEOFENCE
    assert not status.onboard_control_sensors_enabled & M.MAV_SYS_STATUS_GEOFENCE
    assert status.onboard_control_sensors_health & M.MAV_SYS_STATUS_GEOFENCE
    assert vehicle.params["FENCE_ENABLE"] == 0


def test_refused_initial_parameters_are_one_clear_error(vehicle_factory):
    from vehicles.errors import VehicleConfigError

    with pytest.raises(VehicleConfigError, match="FENCE_ALT_MIN >= FENCE_ALT_MAX"):
        vehicle_factory(initial_params={"FENCE_ALT_MIN": 90.0, "FENCE_ALT_MAX": 50.0})
