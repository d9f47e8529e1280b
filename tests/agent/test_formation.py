"""The formation exchange before arming (mission.agent.formation) over a real zenoh router: each
agent takes every aircraft's start position from the first state that aircraft published,
even when one aircraft armed and flew on before another had looked."""

import dataclasses
import time
import uuid

import pytest

from mission.agent.formation import exchange_start_positions
from mission.agent.runner import own_state, state_message
from mission.bus import BusConfig, SwarmBus
from mission.link.base import VehicleState
from tests.agent.params import agent_params

pytestmark = pytest.mark.integration


class HeldVehicle:
    """The link's side the exchange reads: the vehicle's latest telemetry (held at its start)."""

    def __init__(self, x, y):
        self.sample = VehicleState(
            0.0, (x, y, 100.0), (0.0, 20.0, 0.0), 47.4, 8.5, 588.0, 1.5, 1.5, 0.0, 0.0, 20.0, 20.0, "GUIDED", False
        )

    def state(self):
        return self.sample

    def wait_state(self, newer_than_s=None, timeout_s=1.0):
        return self.sample


def test_the_first_state_each_aircraft_published_is_its_start_position(router):
    config = BusConfig(swarm="t" + uuid.uuid4().hex[:10], connect=(router.endpoint,))
    one_p = agent_params(id=1, role="leader", order={1: 0, 2: 1})
    two_p = agent_params(id=2, order={1: 0, 2: 1})
    one_v, two_v = HeldVehicle(10.0, 0.0), HeldVehicle(0.0, 15.0)
    with SwarmBus(config, own_id=1) as one, SwarmBus(config, own_id=2) as two:
        assert one.wait_until(lambda b: b.alive_ids() == {1, 2}, 5.0)
        # Arrange: 2 has published its start (so 1's exchange can end), but has not polled since
        st = two_v.state()
        two.publish_state(state_message(2, "follower", st, own_state(st), None, None, None, False))
        heard_by_one = exchange_start_positions(one_v, one, one_p, [1, 2], timeout_s=5.0)
        # 1 arms and flies on: 30 states further and further away, before 2 looks
        for k in range(1, 31):
            one_v.sample = dataclasses.replace(one_v.sample, time_s=0.05 * k, position_enu_m=(10.0 + k, 0.0, 100.0))
            st = one_v.state()
            one.publish_state(state_message(1, "leader", st, own_state(st), None, 0, 1, False))
        assert two.wait_until(lambda b: b.latest(1) is not None and b.latest(1).msg.x_m == 40.0, 5.0)
        # Act
        t0 = time.monotonic()
        heard_by_two = exchange_start_positions(two_v, two, two_p, [1, 2], timeout_s=5.0)
        # Assert: both agents hold the same snapshot, the start positions, at once
        assert heard_by_one.positions == heard_by_two.positions == {1: (10.0, 0.0), 2: (0.0, 15.0)}
        assert heard_by_one.missing == heard_by_two.missing == ()
        assert time.monotonic() - t0 < 1.0
        assert one.stats.dropped_total == two.stats.dropped_total == 0


def test_a_peer_that_arms_first_is_not_taken_for_a_clock_jump(router):
    # Arrange: both held at t = 0 exchange their starts; then 1 arms 0.6 s wall before 2 at 3x, so
    # its clock runs 1.8 s ahead of 2's, beyond the bus's 1 s clock slack
    config = BusConfig(swarm="t" + uuid.uuid4().hex[:10], connect=(router.endpoint,))
    one_v, two_v = HeldVehicle(10.0, 0.0), HeldVehicle(0.0, 15.0)
    with SwarmBus(config, own_id=1) as one, SwarmBus(config, own_id=2) as two:
        assert one.wait_until(lambda b: b.alive_ids() == {1, 2}, 5.0)
        st = two_v.state()
        two.publish_state(state_message(2, "follower", st, own_state(st), None, None, None, False))
        exchange_start_positions(one_v, one, agent_params(id=1, role="leader"), [1, 2], timeout_s=5.0)
        exchange_start_positions(two_v, two, agent_params(id=2), [1, 2], timeout_s=5.0)
        # Act: 1 flies; 2's clock has just started
        for k in range(3):
            one_v.sample = dataclasses.replace(
                one_v.sample, time_s=1.8 + 0.05 * k, position_enu_m=(40.0 + k, 0.0, 100.0)
            )
            st = one_v.state()
            one.publish_state(state_message(1, "leader", st, own_state(st), None, 0, 1, False))
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and (two.latest(1) is None or two.latest(1).msg.time_s < 1.85):
            two.poll(own_time_s=0.0)  # as its ticks do, on its own clock
            time.sleep(0.002)
        # Assert: 2 takes every one of them as they come
        assert two.latest(1).msg.time_s == pytest.approx(1.9)
        assert two.stats.dropped_total == 0 and two.stats.restarts == 0


def test_an_aircraft_not_heard_is_reported_missing_after_the_timeout(router):
    config = BusConfig(swarm="t" + uuid.uuid4().hex[:10], connect=(router.endpoint,))
    with SwarmBus(config, own_id=2) as two:
        heard = exchange_start_positions(HeldVehicle(0.0, 15.0), two, agent_params(id=2), [1, 2], timeout_s=0.3)
    assert heard.positions == {2: (0.0, 15.0)} and heard.missing == (1,)
