"""Errors of the JSBSim bridge, under the stack's one exception root."""

from mission.errors import MissionError


class SimulatorError(MissionError):
    """JSBSim could not load, trim or fly the requested aircraft/state."""
