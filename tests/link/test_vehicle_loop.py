"""The vehicle's serving loop sleeps until its next physics step: a flying vehicle wakes once
per step, whatever its links, streams and input look like, and vehicles sharing a thread wake it
once per step together. (It once woke for a stream's due time between two steps and found
nothing to send until the step came, a busy loop; and for good on a link with no peer or a
stream turned off: a vehicle waiting for its agent spun a whole core. Later, ten vehicles on
ten phases of their step, each woken by its agent's setpoints, woke their thread ~700 times a
second.) A slow machine only makes fewer passes, so the bounds cannot fail on one."""

import threading
import time

import pytest

from tests.link.conftest import make_vehicle, port_of, start_vehicle
from vehicles.endpoint import loop, serve_many
from vehicles.mavlink_profile import mavlink as M

# a vehicle endpoint and a link over real UDP sockets on loopback, on the wall clock
pytestmark = pytest.mark.integration

PHYSICS_HZ = 50.0


@pytest.fixture
def passes(monkeypatch):
    """Counts the loop's passes (each one blocking wait) from now on."""
    count = [0]
    real = loop._sleep_until_input

    def counting(*args):
        count[0] += 1
        return real(*args)

    monkeypatch.setattr(loop, "_sleep_until_input", counting)
    return count


def _received(endpoint) -> int:
    return sum(v for k, v in endpoint.stats().items() if k.startswith("link") and k.endswith("_received"))


def _bound(sim_s: float) -> float:
    """One pass per physics step (20% for a wake-up that comes a hair early), however many
    vehicles share the thread and whatever they receive."""
    return 1.2 * PHYSICS_HZ * sim_s + 5


def _over_a_second(passes, vehicles) -> tuple[float, int]:
    """(simulated seconds flown, loop passes) over one wall second of serving ``vehicles``."""
    t0, n0 = max(v.clock.now_s() for v in vehicles), passes[0]
    time.sleep(1.0)
    return max(v.clock.now_s() for v in vehicles) - t0, passes[0] - n0


def test_a_vehicle_with_no_peer_wakes_once_per_physics_step(passes):
    vehicle = start_vehicle(time_scale=1.0)
    try:
        sim_s, n = _over_a_second(passes, [vehicle])
    finally:
        vehicle.stop()
    assert sim_s > 0.5 and n <= _bound(sim_s), (n, sim_s)


def test_streams_on_and_off_do_not_wake_it_between_steps(passes, link_factory):
    vehicle = start_vehicle(time_scale=1.0)
    try:
        link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}")
        link.connect(timeout_s=5.0)
        link.set_message_interval(M.MAVLINK_MSG_ID_ATTITUDE, 20.0)  # 20 Hz on the 50 Hz grid
        link.set_message_interval(M.MAVLINK_MSG_ID_VFR_HUD, -1.0)  # off (MAVLink: -1 disables)
        received0 = _received(vehicle)
        sim_s, n = _over_a_second(passes, [vehicle])
        received = _received(vehicle) - received0
    finally:
        vehicle.stop()
    assert sim_s > 0.5 and n <= _bound(sim_s), (n, sim_s, received)


def test_vehicles_sharing_a_thread_wake_it_together_once_per_step(passes, link_factory):
    # Arrange: three vehicles held on the ground, armed one after the other at different phases
    # of their 20 ms step (as their agents arm them), served by one thread
    vehicles = [make_vehicle(system_id=k, time_scale=1.0, hold_until_armed=True) for k in (1, 2, 3)]
    stop = threading.Event()
    thread = threading.Thread(target=serve_many, args=(vehicles, stop), daemon=True)
    thread.start()
    try:
        links = [link_factory(f"udpout:127.0.0.1:{port_of(v)}", system_id=v.system_id) for v in vehicles]
        for link in links:
            link.connect(timeout_s=5.0)
        for link in links:
            link.arm()
            time.sleep(0.007)  # a phase apart, not a wait for anything
        assert not any(v.held for v in vehicles)
        # Act
        sim_s, n = _over_a_second(passes, vehicles)
    finally:
        stop.set()
        thread.join(5.0)
    # Assert: one wake-up per step for all three (on three phases it was three)
    assert sim_s > 0.5 and n <= _bound(sim_s), (n, sim_s)


def test_input_to_a_flying_vehicle_is_read_at_its_steps_and_none_is_lost(passes, link_factory):
    # Arrange: a flying vehicle and a sender of 400 frames a second (an agent sends 20)
    vehicle = start_vehicle(time_scale=1.0)
    try:
        link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}")
        link.connect(timeout_s=5.0)
        received0, t0, n0 = _received(vehicle), vehicle.clock.now_s(), passes[0]
        # Act
        sent = 0
        end = time.monotonic() + 1.0
        while time.monotonic() < end and sent < 1000:
            link.send_bank(0.1)
            sent += 1
            time.sleep(0.0025)
        deadline = time.monotonic() + 5.0
        while _received(vehicle) - received0 < sent and time.monotonic() < deadline:
            time.sleep(0.02)
        sim_s, n = vehicle.clock.now_s() - t0, passes[0] - n0
        received = _received(vehicle) - received0
    finally:
        vehicle.stop()
    # Assert: every frame read, and it woke for its steps only
    assert received >= sent > 100, (received, sent)
    assert sim_s > 0.5 and n <= _bound(sim_s), (n, sim_s, sent)
