"""How long the swarm has flown under agent control: from each aircraft's first stamp after the
one it was held at (the formation exchange publishes the held state; the agent's first tick waits
for a fresh sample), so every flight log covers the whole duration from its own first tick."""

from types import SimpleNamespace

import pytest

from mission.swarm.run import Swarm


class _Observer:
    def __init__(self):
        self.times: dict[int, float] = {}

    def poll(self):
        pass

    def latest(self, i):
        t = self.times.get(i)
        return None if t is None else SimpleNamespace(msg=SimpleNamespace(time_s=t))


def _swarm(ids):
    swarm = Swarm.__new__(Swarm)  # the bookkeeping only: no processes
    swarm.ids = list(ids)
    swarm.held_time, swarm.first_time, swarm.last_time = {}, {}, {}
    swarm.observer = _Observer()
    return swarm


def test_flown_time_counts_from_the_first_stamp_after_the_held_one():
    swarm = _swarm([1, 2])
    obs = swarm.observer
    obs.times = {1: 0.0, 2: 0.0}  # both held at their start, exchanging positions
    assert swarm.flown_s() == 0.0
    obs.times = {1: 0.05, 2: 0.0}  # 1's agent ticks; 2 still held
    assert swarm.flown_s() == 0.0
    obs.times = {1: 0.30, 2: 0.25}  # 2's first tick came late (0.25 s of its clock)
    assert swarm.flown_s() == 0.0
    obs.times = {1: 10.35, 2: 10.25}
    assert swarm.flown_s() == pytest.approx(10.0)  # 2 has flown 10 s under its agent, 1 has flown 10.3 s


def test_an_aircraft_first_heard_flying_counts_from_its_next_stamp():
    swarm = _swarm([1])
    swarm.observer.times = {1: 3.0}  # the held state was never seen
    swarm.flown_s()
    swarm.observer.times = {1: 3.1}
    swarm.flown_s()
    swarm.observer.times = {1: 5.1}
    assert swarm.flown_s() == pytest.approx(2.0)  # never more than it flew: the swarm flies on a little longer
