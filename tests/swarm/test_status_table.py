"""`mission swarm --status`'s table (mission/swarm/status.py), drawn from a real observer bus."""

from pathlib import Path

import pytest

from mission.bus import SwarmBus
from mission.errors import SwarmError
from mission.plan import build_plan
from mission.scenario import load_scenario
from mission.swarm.options import SwarmOptions
from mission.swarm.run import Swarm
from mission.swarm.status import status_table

CONFIG = Path(__file__).resolve().parents[2] / "config"


def _swarm(tmp_path):
    plan = build_plan(load_scenario(CONFIG / "case1.toml"))
    return plan, Swarm(plan, SwarmOptions(scenario_path=CONFIG / "case1.toml", log_dir=tmp_path))


def test_a_row_per_aircraft_not_yet_heard(tmp_path, capsys):
    plan, swarm = _swarm(tmp_path)
    swarm.observer = SwarmBus(check_unique=False)  # not opened: nothing heard, nothing to close
    status_table(plan)(swarm, 12.5)
    err = capsys.readouterr().err
    assert "t =    12.5 s" in err
    assert err.count("(not heard)") == len(plan.vehicles)


def test_a_swarm_not_started_is_refused(tmp_path):
    plan, swarm = _swarm(tmp_path)
    with pytest.raises(SwarmError, match="observer bus is not open"):
        status_table(plan)(swarm, 0.0)
