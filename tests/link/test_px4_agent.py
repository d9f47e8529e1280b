"""The agent's link against a px4 vehicle over real sockets (docs/reference/px4.md): it detects
PX4 from the heartbeat, streams setpoints before OFFBOARD, confirms OFFBOARD by heartbeat, holds
speed and height with attitude + thrust, and a vehicle whose setpoints stop falls back to its
COM_OBL_RC_ACT mode; an ArduPlane-style agent's setpoints are no proof of life to it."""

import math
import time

import pytest

from mission.errors import CommandRejected
from mission.link.px4 import Px4Profile
from vehicles.mavlink_profile import mavlink as M
from vehicles.px4 import facts
from vehicles.px4.endpoint import Px4Endpoint
from vehicles.registry import make_backend

from .conftest import ORIGIN, PROFILES, make_initial, port_of

pytestmark = pytest.mark.integration  # real sockets, wall-clock waits


@pytest.fixture
def px4_vehicle():
    v = Px4Endpoint(
        make_backend("mock", make_initial(), roll_rate_dps=90.0),
        system_id=7,
        urls=["udpin:127.0.0.1:0"],
        home=(ORIGIN.lat_deg, ORIGIN.lon_deg, ORIGIN.alt_m),
        time_scale=PROFILES["mock"].time_scale,
        initial_params={"COM_OBL_RC_ACT": 5.0, "COM_OF_LOSS_T": 1.0},
    ).start()
    yield v
    v.stop()


@pytest.fixture
def px4_link(px4_vehicle, link_factory):
    link = link_factory(f"udpout:127.0.0.1:{port_of(px4_vehicle)}")
    info = link.connect(5.0)
    assert info.autopilot == M.MAV_AUTOPILOT_PX4
    return link


def fly_for(link, wall_s: float, bank: float = 0.0, hz: float = 20.0) -> None:
    end = time.monotonic() + wall_s
    while time.monotonic() < end:
        link.send_bank(bank)
        time.sleep(1.0 / hz)


def test_the_link_picks_the_px4_profile_and_names_px4_modes(px4_link):
    assert isinstance(px4_link.profile, Px4Profile) and px4_link.steer_mode == "OFFBOARD"
    first = px4_link.wait_state(timeout_s=3.0)  # may predate the profile: the next one does not
    assert px4_link.wait_state(newer_than_s=first.time_s, timeout_s=3.0).mode == "STABILIZED"


def test_offboard_is_taken_after_streaming_and_confirmed_by_heartbeat(px4_vehicle, px4_link, speed):
    px4_link.prepare_guided(speed, 110.0)
    assert px4_vehicle.mode_name == "OFFBOARD" and px4_vehicle.armed
    assert px4_link.wait_state(timeout_s=2.0).mode == "OFFBOARD"
    assert px4_vehicle.proof.count >= 5  # setpoints came before the switch


def test_the_agent_holds_height_and_speed_with_attitude_and_thrust(px4_vehicle, px4_link, speed):
    px4_link.prepare_guided(speed, 115.0)
    fly_for(px4_link, 6.0, bank=math.radians(10))  # 24 s of vehicle time, turning
    st = px4_link.wait_state(timeout_s=2.0)
    assert st.mode == "OFFBOARD"
    assert st.position_enu_m[2] == pytest.approx(115.0, abs=4.0)
    assert st.airspeed_mps == pytest.approx(speed, abs=2.0)
    assert st.bank_rad == pytest.approx(math.radians(10), abs=math.radians(2))
    assert px4_vehicle.counters["offboard_losses"] == 0


def test_stopped_setpoints_fall_back_to_com_obl_rc_act(px4_vehicle, px4_link, speed):
    px4_link.prepare_guided(speed, 100.0)
    fly_for(px4_link, 1.0)
    hb = px4_link.wait_heartbeat(lambda hb: hb.custom_mode == facts.MODES["AUTO.LOITER"], timeout_s=3.0)
    assert hb.autopilot == M.MAV_AUTOPILOT_PX4 and px4_vehicle.loitering
    later = px4_link.wait_state(timeout_s=2.0)
    assert px4_link.wait_state(newer_than_s=later.time_s, timeout_s=2.0).mode == "AUTO.LOITER"


def test_arduplane_setpoints_are_no_proof_of_life(px4_vehicle, px4_link):
    from mission.link.steering import Steering

    ardu = Steering(px4_link, px4_link.telemetry)  # the roll-only mask 198
    end = time.monotonic() + 1.5
    while time.monotonic() < end:
        ardu.send_bank(0.2)
        time.sleep(0.05)
    with pytest.raises(CommandRejected, match="TEMPORARILY_REJECTED"):
        px4_link.set_mode("OFFBOARD")
    assert px4_vehicle.proof.count == 0


def test_guided_commands_are_unsupported(px4_link):
    with pytest.raises(CommandRejected, match="UNSUPPORTED"):
        px4_link.commands.set_airspeed(20.0)
