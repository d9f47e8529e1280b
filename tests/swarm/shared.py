"""Swarms the swarm tests fly more than once."""

from mission.plan import build_plan
from mission.scenario import load_scenario
from mission.swarm.run import SwarmOptions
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
