"""Scenario files (docs/reference/scenario.md): the validated model and its loader."""

from mission.scenario.loader import load_scenario, scenario_from_dict, scenario_from_toml
from mission.scenario.model import (
    GuidanceSettings,
    LeaderRule,
    Origin,
    SafetySettings,
    Scenario,
    SimSettings,
    VehicleSpec,
    World,
)

__all__ = [
    "load_scenario",
    "scenario_from_dict",
    "scenario_from_toml",
    "GuidanceSettings",
    "LeaderRule",
    "Origin",
    "SafetySettings",
    "Scenario",
    "SimSettings",
    "VehicleSpec",
    "World",
]
