"""ArduPlane's reactions on the vehicle, through the link (docs/reference/arduplane.md): lost
setpoints fly back to the GUIDED target and loiter there (no failsafe); DO_REPOSITION moves that
target and sets its radius and direction; the long failsafe comes from lost GCS heartbeats
(SYSID_MYGCS only) or a lost RC link, with ArduPlane's defaults and actions."""

import math
import time

import numpy as np
import pytest

from mission.errors import CommandRejected
from vehicles.mavlink_profile import MAV_CMD_GUIDED_CHANGE_HEADING
from vehicles.mavlink_profile import mavlink as M

from .conftest import ORIGIN, make_initial, port_of
from .raw_station import RawStation

pytestmark = pytest.mark.integration  # real sockets, wall-clock waits
FAST = 10.0  # vehicle seconds per wall second: orbits take a minute of vehicle time


def orbit_of(link, seconds: float):
    """Distance from the origin of ``link``'s frame and mean turn rate over ``seconds`` of vehicle time."""
    first = link.wait_state()
    states = [first]
    while states[-1].time_s - first.time_s < seconds:
        states.append(link.wait_state(newer_than_s=states[-1].time_s))
    return states


def distances_to(states, east: float, north: float) -> np.ndarray:
    return np.array([math.hypot(s.position_enu_m[0] - east, s.position_enu_m[1] - north) for s in states])


def fly_until(link, predicate, timeout_wall_s: float = 60.0, send=lambda: None):
    deadline = time.monotonic() + timeout_wall_s
    while True:
        state = link.wait_state()
        if predicate(state):
            return state
        assert time.monotonic() < deadline, "never reached"
        send()


@pytest.fixture
def fast_guided(vehicle_factory, link_factory, speed):
    vehicle = vehicle_factory(time_scale=FAST)
    link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}")
    link.connect(5.0)
    link.prepare_guided(speed, 100.0)
    return vehicle, link


def test_lost_setpoints_fly_back_to_where_guided_was_entered_and_loiter_there(fast_guided):
    vehicle, link = fast_guided
    lat, lon, _alt, radius, ccw = vehicle.guided_target
    east, north, _ = ORIGIN.to_enu(lat, lon, 0.0)
    # where it was when GUIDED came (it started at the origin, flying north at 20 m/s, 10x)
    assert math.hypot(east, north) < 60.0 and radius == 60.0 and not ccw

    def away(s):
        return math.hypot(s.position_enu_m[0] - east, s.position_enu_m[1] - north)

    fly_until(link, lambda s: away(s) > 400.0, send=lambda: link.send_bank(0.0))
    text = link.wait_statustext("loitering at GUIDED target", timeout_s=3.0)
    assert "3 s" in text
    # Longer than FS_LONG_TIMEOUT (5 s): no failsafe, it stays GUIDED and circles its target.
    fly_until(link, lambda s: away(s) < 300.0)
    states = orbit_of(link, 60.0)
    assert all(s.mode == "GUIDED" for s in states) and vehicle.failsafe == "none"
    assert vehicle.counters["failsafe_long"] == vehicle.counters["failsafe_gcs"] == 0
    held = vehicle.guided_target[3]  # 60 m asked; the damaged right side (12 deg) holds ~240 m
    assert np.median(distances_to(states[-200:], east, north)) == pytest.approx(240.0, rel=0.1)
    assert held == 60.0
    assert np.median([s.turn_rate_radps for s in states[-200:]]) < 0  # clockwise: WP_LOITER_RAD > 0


def test_do_reposition_moves_the_target_and_sets_radius_and_direction(fast_guided):
    vehicle, link = fast_guided
    lat, lon, alt = ORIGIN.to_geodetic(500.0, 300.0, 130.0)
    reply = link.command_int(
        M.MAV_CMD_DO_REPOSITION,
        M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        (-1.0, 0.0, 150.0, 1.0),  # speed unchanged, no flags, radius 150 m, counter-clockwise
        int(round(float(lat) * 1e7)),
        int(round(float(lon) * 1e7)),
        130.0,
    )
    assert reply == M.MAV_RESULT_ACCEPTED
    target = vehicle.guided_target
    assert target[2] == pytest.approx(ORIGIN.alt_m + 130.0) and target[3:] == (150.0, True)
    fly_until(link, lambda s: math.hypot(s.position_enu_m[0] - 500.0, s.position_enu_m[1] - 300.0) < 200.0)
    states = orbit_of(link, 60.0)[-200:]
    assert np.median(distances_to(states, 500.0, 300.0)) == pytest.approx(150.0, rel=0.1)
    assert np.median([s.turn_rate_radps for s in states]) > 0  # counter-clockwise: left turns
    assert states[-1].position_enu_m[2] == pytest.approx(130.0, abs=3.0)
    # A second GUIDED keeps it (Plane::set_mode: already in the mode); leaving and re-entering resets it.
    link.set_mode("GUIDED")
    assert vehicle.guided_target[3:] == (150.0, True)
    link.set_mode("FBWA")
    link.set_mode("GUIDED")
    assert vehicle.guided_target[3:] == (60.0, False)


def test_do_reposition_outside_guided_fails_and_bad_locations_are_denied(vehicle, link):
    lat, lon, _ = ORIGIN.to_geodetic(100.0, 0.0, 100.0)
    x, y = int(round(float(lat) * 1e7)), int(round(float(lon) * 1e7))
    rel = M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT

    def reposition(params, x=x, y=y, z=100.0, frame=rel):
        try:
            return link.command_int(M.MAV_CMD_DO_REPOSITION, frame, params, x, y, z)
        except CommandRejected as exc:
            return exc.result

    assert reposition((-1, 0, 0, 0)) == M.MAV_RESULT_FAILED  # FBWA, no CHANGE_MODE flag
    assert reposition((-1, 0, 0, 0), x=91 * 10**7) == M.MAV_RESULT_DENIED  # check_latlng
    assert reposition((-1, 0, 0, 0), z=math.nan) == M.MAV_RESULT_DENIED
    assert reposition((-1, 0, 0, 0), frame=M.MAV_FRAME_BODY_FRD) == M.MAV_RESULT_DENIED
    assert vehicle.mode_name == "FBWA"
    assert reposition((-1, M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 80, 0)) == M.MAV_RESULT_ACCEPTED
    assert vehicle.mode_name == "GUIDED" and vehicle.guided_target[3:] == (80.0, False)


def test_do_reposition_outside_the_fence_is_denied(vehicle_factory, link_factory, speed):
    fence = {"FENCE_ENABLE": 1, "FENCE_TYPE": 2, "FENCE_RADIUS": 300.0, "RTL_ALTITUDE": 100.0}
    vehicle = vehicle_factory(initial_params=fence)
    link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}")
    link.connect(5.0)
    link.prepare_guided(speed, 100.0)
    lat, lon, _ = ORIGIN.to_geodetic(500.0, 0.0, 100.0)
    with pytest.raises(CommandRejected) as refused:
        link.command_int(
            M.MAV_CMD_DO_REPOSITION,
            M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            (-1, 0, 0, 0),
            int(round(float(lat) * 1e7)),
            int(round(float(lon) * 1e7)),
            100.0,
        )
    assert refused.value.result == M.MAV_RESULT_DENIED


def gcs_heartbeat(station: RawStation) -> None:
    station.send(M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))


@pytest.mark.parametrize("action, mode", [(1, "RTL"), (0, "GUIDED"), (2, "FBWA")])
def test_gcs_heartbeat_loss_takes_fs_long_actn_and_the_agents_heartbeats_do_not_count(
    vehicle_factory, link_factory, speed, action, mode
):
    vehicle = vehicle_factory(initial_params={"FS_GCS_ENABL": 1, "FS_LONG_ACTN": action, "FS_LONG_TIMEOUT": 5})
    link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}")  # the agent: the vehicle's own system id
    link.connect(5.0)
    gcs = RawStation(port_of(vehicle), system_id=255)
    try:
        link.prepare_guided(speed, 100.0)
        t0 = link.wait_state().time_s
        while link.wait_state().time_s - t0 < 8.0:  # GCS heartbeats at ~2 Hz: no failsafe
            gcs_heartbeat(gcs)
            link.send_bank(0.0)
            time.sleep(0.1)
        assert vehicle.failsafe == "none"
        last = link.wait_state().time_s  # the GCS goes quiet; the agent keeps its heartbeats and setpoints
        text = link.wait_statustext("GCS Failsafe On", timeout_s=10.0)
        hb = link.wait_heartbeat(lambda h: h.system_status == M.MAV_STATE_CRITICAL)
        assert link.wait_state().time_s - last >= 5.0 - 0.6
        assert text == f"GCS Failsafe On: switched to {mode}"
        assert vehicle.mode_name == mode and vehicle.failsafe == "gcs" and hb.custom_mode == vehicle.mode
        assert vehicle.counters["failsafe_gcs"] == 1
        gcs_heartbeat(gcs)
        assert "Cleared" in link.wait_statustext("GCS Failsafe Cleared")
        assert vehicle.mode_name == mode  # ArduPlane does not switch back
    finally:
        gcs.close()


def test_gcs_failsafe_is_off_by_default_and_only_sysid_mygcs_counts(vehicle_factory, link_factory, speed):
    vehicle = vehicle_factory(time_scale=FAST)
    assert vehicle.params["FS_GCS_ENABL"] == 0 and vehicle.params["FS_LONG_TIMEOUT"] == 5.0
    assert vehicle.params["FS_LONG_ACTN"] == 0 and vehicle.params["SYSID_MYGCS"] == 255
    link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}")
    link.connect(5.0)
    link.prepare_guided(speed, 100.0)
    orbit_of(link, 20.0)
    assert vehicle.failsafe == "none"  # no GCS at all for 20 s, FS_GCS_ENABL 0
    other = RawStation(port_of(vehicle), system_id=254)
    try:
        link.set_param("SYSID_MYGCS", 254)
        link.set_param("FS_GCS_ENABL", 1)  # its timer started at boot: 20 s ago, and 254 is now the GCS
        assert "GCS Failsafe On" in link.wait_statustext("GCS Failsafe On")
        gcs_heartbeat(other)
        assert "Cleared" in link.wait_statustext("GCS Failsafe Cleared")
    finally:
        other.close()


def test_rc_loss_gives_the_short_then_the_long_failsafe(vehicle_factory, link_factory, speed):
    vehicle = vehicle_factory(initial_params={"FS_LONG_ACTN": 1, "FS_SHORT_ACTN": 0})
    link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}")
    link.connect(5.0)
    link.prepare_guided(speed, 100.0)
    vehicle.set_rc_link(False)
    assert link.wait_statustext("RC Short Failsafe", timeout_s=5.0) == "RC Short Failsafe On"  # GUIDED, action 0
    assert vehicle.mode_name == "GUIDED" and vehicle.failsafe == "short"
    assert link.wait_statustext("RC Long", timeout_s=5.0) == "RC Long Failsafe On: switched to RTL"
    assert vehicle.mode_name == "RTL" and vehicle.counters["failsafe_long"] == 1
    vehicle.set_rc_link(True)
    assert link.wait_statustext("RC Long Failsafe Cleared", timeout_s=5.0)


def test_a_vehicle_starts_with_arduplanes_defaults(vehicle_factory):
    from vehicles.arduplane import DEFAULTS

    vehicle = vehicle_factory(initial=make_initial())
    for name, value in DEFAULTS.items():
        assert vehicle.params[name] == value, name


def test_guided_change_heading_is_held_while_no_roll_is_forced(fast_guided):
    vehicle, link = fast_guided
    assert link.command_int(MAV_CMD_GUIDED_CHANGE_HEADING, 0, (1, 90.0, 2.0)) == M.MAV_RESULT_ACCEPTED  # east
    state = fly_until(link, lambda s: abs(math.remainder(s.course_rad - 0.0, 2 * math.pi)) < 0.05, 30.0)
    later = orbit_of(link, 5.0)
    assert all(abs(math.remainder(s.course_rad, 2 * math.pi)) < 0.1 for s in later), state  # holding east
    with pytest.raises(CommandRejected) as refused:
        link.command_int(MAV_CMD_GUIDED_CHANGE_HEADING, 0, (1, 360.0, 2.0))
    assert refused.value.result == M.MAV_RESULT_DENIED
    link.set_mode("FBWA")
    with pytest.raises(CommandRejected) as refused:
        link.command_int(MAV_CMD_GUIDED_CHANGE_HEADING, 0, (1, 90.0, 2.0))
    assert refused.value.result == M.MAV_RESULT_FAILED


def test_mask_71_forces_the_pitch_from_q_too(fast_guided):
    """The attitude used (mask 71): ArduPlane flies q's pitch as well, not its altitude hold."""
    vehicle, link = fast_guided
    pitch = math.radians(5.0)
    q = [math.cos(pitch / 2), 0.0, math.sin(pitch / 2), 0.0]  # wings level, 5 deg nose up
    start = link.wait_state().position_enu_m[2]

    def send():
        link.send(M.MAVLink_set_attitude_target_message(0, 7, 1, 71, q, 0.0, 0.0, 0.0, 0.5))

    fly_until(link, lambda s: s.position_enu_m[2] > start + 15.0, 30.0, send=send)
    assert vehicle.counters["setpoints_applied"] > 0
