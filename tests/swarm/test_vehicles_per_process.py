"""`mission swarm --vehicles-per-process K`: mock vehicles share processes, agents do not."""

import os
import subprocess
import sys

import pytest

from mission.report.summary import load_tracks
from mission.swarm.run import Swarm
from tests.conftest import CONFIG
from tests.swarm.shared import case1_sharing_processes

pytestmark = [pytest.mark.integration]


def test_five_aircraft_on_two_vehicle_processes_all_fly_under_their_own_agents(tmp_path):
    # Arrange: case 1's five pursuers, vehicles 3 to a process -> [1, 2, 3] and [4, 5]
    plan, opts = case1_sharing_processes(tmp_path)
    # Act
    with Swarm(plan, opts) as swarm:
        procs = swarm.vehicle_processes()
        urls = dict(swarm.vehicle_urls)
        pids = swarm.pids()
        flown = swarm.run_for(10.0)
    # Assert
    assert [c.name for c in procs] == ["vehicles-1-3", "vehicles-4-5"]
    assert sorted(urls) == [1, 2, 3, 4, 5] and len(set(urls.values())) == 5
    assert len(set(pids)) == 1 + 2 + 5  # the one router, two vehicle processes, an agent per aircraft
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    assert flown >= 10.0
    tracks = load_tracks(tmp_path, swarm.ids)
    for vid in swarm.ids:  # each agent flew its own aircraft: its log starts where the scenario put it
        x0, y0 = plan.scenario.vehicle(vid).position_m
        tr = tracks[vid]
        assert abs(tr.x[0] - x0) < 5.0 and abs(tr.y[0] - y0) < 5.0


@pytest.mark.parametrize(
    "flags, words",
    [
        (["--id", "1", "--id", "1"], "each vehicle once"),
        (["--id", "1", "--id", "2", "--backend", "jsbsim"], "only mock vehicles"),
        (["--id", "1", "--id", "2", "--mavlink", "udpin:127.0.0.1:14999"], "use port 0"),
    ],
)
def test_shared_vehicle_process_refuses_what_cannot_work(flags, words):
    res = subprocess.run(
        [sys.executable, "-m", "mission.cli.vehicle", "--scenario", str(CONFIG / "case1.toml"), *flags],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 2 and words in res.stderr and res.stderr.strip().count("\n") == 0


def test_swarm_refuses_a_bad_vehicles_per_process():
    res = subprocess.run(
        [sys.executable, "-m", "mission.cli", "swarm", "--vehicles-per-process", "0"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 2 and "--vehicles-per-process must be >= 1" in res.stderr


@pytest.mark.parametrize("flags", [["--hosts"], ["--link", "loss=0.1"], ["--fault", "5:restart-router:2"]])
def test_one_router_is_refused_where_each_aircraft_needs_its_own(flags, tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "mission.cli", "swarm", "--one-router", "--duration", "10", "--log-dir", str(tmp_path)]
        + flags,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2 and "one router for the swarm: not with" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr
