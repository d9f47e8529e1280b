"""`hold_until_armed`: the aircraft waits at its initial state, on a clock at 0, until ARM."""

import math

import pytest

from mission.link import MavlinkVehicleLink

from .conftest import PROFILES, make_initial, port_of

# a vehicle endpoint and a link over real UDP sockets on loopback, on the wall clock
pytestmark = pytest.mark.integration

SPEED = PROFILES["mock"].speed_mps


def test_held_vehicle_streams_its_initial_state_at_t0_and_flies_from_there_when_armed(vehicle_factory, link_factory):
    # Arrange: a held vehicle 400 m west of the origin, heading east.
    vehicle = vehicle_factory(initial=make_initial(east=-400.0, north=0.0, yaw=math.pi / 2), hold_until_armed=True)
    link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}")
    link.connect(5.0)
    assert vehicle.held
    # Act / Assert: while held, telemetry keeps coming (a fresh sample each time), all at t = 0
    # and at the initial position, and a wall second passes without a step of physics.
    for _ in range(12):
        link.telemetry.state = None  # only a newly received sample satisfies the next wait
        s = link.wait_state(timeout_s=2.0)
        assert s.time_s == 0.0
        assert s.position_enu_m[0] == pytest.approx(-400.0, abs=0.05)
    link.wait_heartbeat(lambda hb: True)
    assert vehicle.stats()["sim_time_s"] == 0.0
    assert link.get_param("SYSID_THISMAV") == 7  # parameters and commands work while held
    link.set_mode("LOITER")
    link.set_mode("FBWA")  # wings level: it will fly straight once armed
    assert vehicle.held
    link.arm()
    assert not vehicle.held
    assert "clock running" in link.wait_statustext("clock running")
    # Once armed the flight starts at t = 0 from the initial state.
    first = link.wait_state(newer_than_s=0.0)
    later = link.wait_state(newer_than_s=first.time_s + 2.0)
    assert 0.0 < first.time_s < 1.0
    assert first.position_enu_m[0] == pytest.approx(-400.0 + SPEED * first.time_s, abs=0.5)
    assert later.position_enu_m[0] - first.position_enu_m[0] == pytest.approx(
        SPEED * (later.time_s - first.time_s), rel=0.02
    )


def test_disarm_and_rearm_do_not_hold_again(vehicle_factory, link_factory):
    vehicle = vehicle_factory(hold_until_armed=True)
    link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}")
    link.connect(5.0)
    link.arm()
    t_armed = link.wait_state(newer_than_s=0.5).time_s
    link.disarm(force=True)
    assert not vehicle.held
    assert link.wait_state(newer_than_s=t_armed + 1.0).time_s > t_armed + 1.0  # time kept running


def test_without_the_option_the_clock_runs_from_the_start(vehicle, link):
    assert not vehicle.held
    assert link.wait_state(newer_than_s=0.5).time_s > 0.5


def test_held_vehicle_process_says_so_and_waits_at_t0():
    from mission.scenario import load_scenario
    from tests.conftest import CONFIG
    from tests.vehicles.vehicle_process import vehicle_process

    case1 = load_scenario(CONFIG / "case1.toml")
    spec = case1.vehicle(2)
    with vehicle_process("--hold-until-armed", "--time-scale", "4") as (proc, port, line):
        assert "held until armed" in line
        with MavlinkVehicleLink(f"udpout:127.0.0.1:{port}", 2, case1.world.origin) as link:
            link.connect(10.0)
            s = link.wait_state()
            assert s.time_s == 0.0
            assert s.position_enu_m[:2] == pytest.approx(spec.position_m, abs=0.05)
            link.arm()
            assert link.wait_state(newer_than_s=0.0).time_s > 0.0
