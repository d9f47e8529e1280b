"""Swarms the swarm tests fly more than once."""

import os

import pytest

from mission.plan import build_plan
from mission.report.summary import load_tracks, swarm_summary
from mission.scenario import load_scenario
from mission.swarm.run import Swarm, SwarmOptions
from tests.conftest import CONFIG


def case1_sharing_processes(log_dir, **options):
    """(plan, options) of case 1's five pursuers at 5x for 10 s: mock vehicles 3 to a process
    ([1, 2, 3] and [4, 5]), one router; ``options`` adds to or overrides the SwarmOptions."""
    path = CONFIG / "case1.toml"
    base = dict(
        scenario_path=path,
        time_scale=5.0,
        duration_s=10.0,
        log_dir=log_dir,
        roll_rate_dps=1000.0,
        vehicles_per_process=3,
        one_router=True,
    )
    return build_plan(load_scenario(path)), SwarmOptions(**{**base, **options})


def fly_jsbsim_swarm(name: str, time_scale: float, duration_s: float, log_dir):
    """Fly ``config/NAME.toml`` on JSBSim vehicles through the full stack for ``duration_s``
    vehicle seconds, check that no process outlives the swarm, and return ``(plan, summary,
    tracks, swarm)`` with the summary judged from the flight logs, as `mission report` would."""
    path = CONFIG / f"{name}.toml"
    plan = build_plan(load_scenario(path))
    opts = SwarmOptions(scenario_path=path, backend="jsbsim", time_scale=time_scale, duration_s=duration_s,
                        log_dir=log_dir)  # fmt: skip
    with Swarm(plan, opts) as swarm:
        pids = swarm.pids()
        flown = swarm.run_for(duration_s)
    for pid in pids:  # nothing left behind
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    tracks = load_tracks(log_dir, swarm.ids)
    summary, _ = swarm_summary(plan, tracks, "swarm-jsbsim", flown)
    return plan, summary, tracks, swarm
