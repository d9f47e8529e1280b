"""Dependencies go one way: ``mission`` may import ``vehicles`` and ``sim_bridge``, never the reverse."""

import ast
from pathlib import Path

import pytest

from tests.conftest import ROOT


@pytest.mark.parametrize("package", ["vehicles", "sim_bridge"])
def test_vehicle_side_never_imports_mission(package):
    offenders = []
    for path in sorted((ROOT / package).rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module or ""]
            offenders += [f"{path.relative_to(ROOT)}: {n}" for n in names if n.split(".")[0] == "mission"]
    assert offenders == []


def test_one_error_root():
    from mission.errors import MissionError as mission_root
    from sim_bridge.errors import SimulatorError
    from vehicles.errors import BackendUnavailable, LinkUrlError, MissionError

    assert mission_root is MissionError
    assert all(issubclass(e, MissionError) for e in (SimulatorError, BackendUnavailable, LinkUrlError))


def test_cli_backend_choices_come_from_the_registry():
    import argparse

    from mission.cli import vehicle
    from vehicles.registry import backend_names

    parser = argparse.ArgumentParser()
    vehicle.add_arguments(parser)
    action = next(a for a in parser._actions if a.dest == "backend")
    assert list(action.choices) == backend_names() == ["mock", "jsbsim"]
    assert Path(vehicle.__file__).exists()
