"""`mission swarm --rt-priority N`: agents SCHED_FIFO N, their vehicles above, routers normal."""

import json
import os

import pytest

from mission.agent.flightlog import latest_log
from mission.realtime import scheduling_of
from mission.swarm.options import vehicle_rt_priority
from mission.swarm.run import Swarm
from tests.swarm.shared import case1_sharing_processes
from tests.test_realtime import needs_rt

pytestmark = [pytest.mark.integration, needs_rt]


def _threads(pid: int) -> set:
    """(policy, priority) of every thread of process ``pid`` (one that ends meanwhile left out)."""
    out = set()
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            out.add(scheduling_of(int(tid)))
        except ProcessLookupError:
            pass
    return out


def test_agents_fly_fifo_with_every_thread_and_their_vehicles_above_them(tmp_path):
    # Arrange: case 1's five pursuers, vehicles 3 to a process, one router
    plan, opts = case1_sharing_processes(tmp_path, rt_priority=20)
    # Act
    with Swarm(plan, opts) as swarm:
        flown = swarm.run_for(5.0)
        agents = {i: _threads(c.pid) for i, c in swarm.agents.items()}
        vehicles = [_threads(c.pid) for c in swarm.vehicle_processes()]
        routers = [_threads(c.pid) for c in swarm.routers.values()]
    # Assert: the zenoh runtime, link and log threads inherited the agent's policy
    assert flown >= 5.0
    assert all(threads == {("fifo", 20)} for threads in agents.values()), agents
    assert vehicles and all(threads == {("fifo", vehicle_rt_priority(20))} for threads in vehicles), vehicles
    assert routers and all(threads == {("other", 0)} for threads in routers), routers
    for i in swarm.ids:  # and each flight log says how its agent was scheduled
        header = json.loads(latest_log(tmp_path, i).read_text().splitlines()[0])["header"]
        assert header["scheduling"] == "fifo 20"
