"""Ctrl-C or a failing test never leaves a swarm's processes running: the in-process ``Swarm``
stops them on KeyboardInterrupt, a `mission swarm` child run by tests/processes.py gets SIGINT
and time to stop its own, and the launcher ends any child still registered at exit
(mission/swarm/procs.py ``end_leftovers``)."""

import sys
import time

import pytest

from mission.swarm import procs
from mission.swarm.run import Swarm
from tests.conftest import CONFIG
from tests.processes import alive, children_of, run_cli
from tests.swarm.shared import case1_sharing_processes

pytestmark = pytest.mark.integration


def test_a_keyboard_interrupt_inside_a_swarm_ends_every_child(tmp_path):
    plan, opts = case1_sharing_processes(tmp_path / "logs", duration_s=60.0)
    pids: list[int] = []
    with pytest.raises(KeyboardInterrupt):
        with Swarm(plan, opts) as swarm:
            pids = swarm.pids()
            assert pids and all(alive(p) for p in pids)
            raise KeyboardInterrupt  # what Ctrl-C raises in pytest's main thread
    assert pids and not [p for p in pids if alive(p)]
    assert not procs.live_children()


def test_ctrl_c_during_a_mission_swarm_child_ends_its_children_too(tmp_path):
    seen: set[int] = set()
    cmd = [sys.executable, "-m", "mission.cli", "swarm", str(CONFIG / "case1.toml"), "--roll-rate", "1000"]
    cmd += ["--time-scale", "5", "--duration", "300", "--one-router", "--vehicles-per-process", "3"]
    cmd += ["--log-dir", str(tmp_path / "logs")]

    def interrupt_once_up(proc):
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline and proc.poll() is None:
            seen.update(children_of(proc.pid))
            if len(seen) >= 8:  # a router, two vehicle processes, five agents
                raise KeyboardInterrupt
            time.sleep(0.2)
        pytest.fail(f"the swarm did not start its 8 children: {sorted(seen)}")

    with pytest.raises(KeyboardInterrupt):
        run_cli(cmd, timeout=300, on_start=interrupt_once_up, capture_output=True)
    assert len(seen) >= 8 and not [p for p in seen if alive(p)]


def test_children_still_registered_at_exit_are_ended_by_their_process_group(tmp_path):
    child = procs.spawn("sleeper", "timeit", ["-n", "1", "import time; time.sleep(60)"], tmp_path)
    assert child in procs.live_children() and alive(child.pid)
    assert procs.end_leftovers(grace_s=2.0) == [child.pid]
    assert not alive(child.pid) and not procs.live_children()
