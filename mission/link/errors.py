"""Link-specific children of the stack's error root."""

from mission.errors import MissionError


class WrongVehicle(MissionError):
    """The system at the other end is not the fixed-wing autopilot we expected."""


class DuplicateSystemId(MissionError):
    """Two autopilots answer with the same system id on one link; refusing to fly either."""
