"""The vehicle's serving loop sleeps until its next physics step: it wakes once per step plus
once per frame it receives, whatever its links and streams look like. (It once woke for a
stream's due time between two steps and found nothing to send until the step came, a busy loop;
and for good on a link with no peer or a stream turned off: a vehicle waiting for its agent
spun a whole core.) A slow machine only makes fewer passes, so the bounds cannot fail on one."""

import threading
import time
from types import SimpleNamespace

import pytest

from tests.link.conftest import make_vehicle, port_of, start_vehicle
from vehicles.endpoint import core, serve_many
from vehicles.mavlink_profile import mavlink as M

PHYSICS_HZ = 50.0


@pytest.fixture
def passes(monkeypatch):
    """Counts the loop's passes (each one select) from now on."""
    count = [0]
    real = core.select.select

    def counting(*args):
        count[0] += 1
        return real(*args)

    monkeypatch.setattr(core, "select", SimpleNamespace(select=counting))
    return count


def _received(endpoint) -> int:
    return sum(v for k, v in endpoint.stats().items() if k.startswith("link") and k.endswith("_received"))


def _bound(sim_s: float, endpoints) -> float:
    """One pass per physics step of each (20% for a step that lands just after a frame) plus one
    per frame received."""
    return len(endpoints) * 1.2 * PHYSICS_HZ * sim_s + sum(_received(e) for e in endpoints) + 5


def test_a_vehicle_with_no_peer_wakes_once_per_physics_step(passes):
    vehicle = start_vehicle(time_scale=1.0)
    try:
        t0, n0 = vehicle.clock.now_s(), passes[0]
        time.sleep(1.0)
        sim_s, n = vehicle.clock.now_s() - t0, passes[0] - n0
    finally:
        vehicle.stop()
    assert sim_s > 0.5 and n <= _bound(sim_s, [vehicle]), (n, sim_s)


def test_streams_on_and_off_do_not_wake_it_between_steps(passes, link_factory):
    vehicle = start_vehicle(time_scale=1.0)
    try:
        link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}")
        link.connect(timeout_s=5.0)
        link.set_message_interval(M.MAVLINK_MSG_ID_ATTITUDE, 20.0)  # 20 Hz on the 50 Hz grid
        link.set_message_interval(M.MAVLINK_MSG_ID_VFR_HUD, -1.0)  # off (MAVLink: -1 disables)
        t0, n0 = vehicle.clock.now_s(), passes[0]
        received0 = _received(vehicle)
        time.sleep(1.0)
        sim_s, n = vehicle.clock.now_s() - t0, passes[0] - n0
        received = _received(vehicle) - received0
    finally:
        vehicle.stop()
    assert sim_s > 0.5 and n <= 1.2 * PHYSICS_HZ * sim_s + received + 5, (n, sim_s, received)


def test_vehicles_sharing_a_thread_wake_only_for_their_own_steps(passes):
    vehicles = [make_vehicle(system_id=k, time_scale=1.0) for k in (1, 2, 3)]
    stop = threading.Event()
    thread = threading.Thread(target=serve_many, args=(vehicles, stop), daemon=True)
    n0 = passes[0]
    thread.start()
    time.sleep(1.0)
    stop.set()
    thread.join(5.0)
    sim_s = max(v.clock.now_s() for v in vehicles)
    assert sim_s > 0.5 and passes[0] - n0 <= _bound(sim_s, vehicles), (passes[0] - n0, sim_s)
