"""A PX4 whose agent died flies its COM_OBL_RC_ACT mode; a restarted agent takes it back by the
start sequence a fresh start runs (setpoints for 1 s, OFFBOARD, confirmed by heartbeat) and
steers again (docs/reference/px4.md#how-the-agent-flies-px4). Real sockets, mock vehicle."""

import math
import time

import pytest

from vehicles.px4 import facts

from .conftest import port_of
from .test_px4_agent import fly_for, px4_vehicle  # noqa: F401 (a fixture)

pytestmark = pytest.mark.integration


def test_a_restarted_agent_takes_offboard_back_from_the_com_obl_rc_act_hold(px4_vehicle, link_factory, speed):  # noqa: F811
    url = f"udpout:127.0.0.1:{port_of(px4_vehicle)}"
    first = link_factory(url)
    first.connect(5.0)
    first.prepare_guided(speed, 100.0)
    fly_for(first, 1.0)
    first.close()  # the agent is killed: no more setpoints
    deadline = time.monotonic() + 5.0
    while px4_vehicle.mode_name != "AUTO.LOITER" and time.monotonic() < deadline:
        time.sleep(0.05)
    assert px4_vehicle.mode_name == "AUTO.LOITER" and px4_vehicle.counters["offboard_losses"] == 1

    second = link_factory(url)
    second.connect(5.0)
    seen = second.wait_state(timeout_s=3.0)  # may predate the profile: the next one does not
    assert second.wait_state(newer_than_s=seen.time_s, timeout_s=3.0).mode == "AUTO.LOITER" and px4_vehicle.armed
    second.prepare_guided(speed, 100.0)  # what `mission start` runs: the same sequence as at a fresh start
    assert px4_vehicle.mode_name == "OFFBOARD"
    fly_for(second, 3.0, bank=math.radians(12))
    st = second.wait_state(timeout_s=2.0)
    assert st.mode == "OFFBOARD" and st.bank_rad == pytest.approx(math.radians(12), abs=math.radians(2))
    assert px4_vehicle.mode_name == "OFFBOARD" and facts.MODES["OFFBOARD"] == px4_vehicle.px4_mode


def test_a_living_agents_hand_over_is_hold_about_its_point_and_take_back_is_offboard(px4_vehicle, link_factory, speed):  # noqa: F811
    link = link_factory(f"udpout:127.0.0.1:{port_of(px4_vehicle)}")
    link.connect(5.0)
    link.prepare_guided(speed, 100.0)
    fly_for(link, 1.0)
    link.hand_over(0.0, 600.0, 130.0, 300.0, True)  # a long safe hold: DO_REPOSITION into Hold
    assert px4_vehicle.mode_name == "AUTO.LOITER" and link.hand_over_mode == "AUTO.LOITER"
    lat, lon, alt = px4_vehicle._nav.centre
    assert px4_vehicle._home_frame.to_enu(lat, lon, alt) == pytest.approx((0.0, 600.0, 130.0), abs=0.5)
    time.sleep(2.0)  # no setpoints, beyond COM_OF_LOSS_T: Hold is no OFFBOARD, so no offboard loss
    assert px4_vehicle.mode_name == "AUTO.LOITER" and px4_vehicle.counters["offboard_losses"] == 0
    link.take_back()  # the hold ended: setpoints first, then OFFBOARD, confirmed by heartbeat
    assert px4_vehicle.mode_name == "OFFBOARD"
    fly_for(link, 3.0, bank=math.radians(-12))
    assert link.wait_state(timeout_s=2.0).bank_rad == pytest.approx(math.radians(-12), abs=math.radians(2))


def test_proof_of_life_while_overridden_lets_an_operator_give_offboard_back(px4_vehicle, link_factory, speed):  # noqa: F811
    from vehicles.endpoint.commands import VehicleCommand
    from vehicles.mavlink_profile import mavlink as M
    from vehicles.px4 import handlers

    link = link_factory(f"udpout:127.0.0.1:{port_of(px4_vehicle)}")
    link.connect(5.0)
    link.prepare_guided(speed, 100.0)
    fly_for(link, 0.5)
    main, sub = facts.split_custom_mode(facts.MODES["POSCTL"])

    def operator(main, sub):  # a ground station's DO_SET_MODE
        cmd = VehicleCommand(M.MAV_CMD_DO_SET_MODE, (1.0, main, sub, 0.0), 0, 0, 0, 0, 0)
        return handlers.run(px4_vehicle, px4_vehicle.links[0], cmd).result

    assert operator(main, sub) == M.MAV_RESULT_ACCEPTED  # the pilot takes over
    end = time.monotonic() + 2.0
    while time.monotonic() < end:  # the agent does not steer, it keeps the offboard signal alive
        link.keep_alive(0.1, time.monotonic())
        time.sleep(0.02)
    assert px4_vehicle.mode_name == "POSCTL" and px4_vehicle.counters["setpoints_outside_guided"] > 5
    main, sub = facts.split_custom_mode(facts.OFFBOARD)
    assert operator(main, sub) == M.MAV_RESULT_ACCEPTED and px4_vehicle.mode_name == "OFFBOARD"
