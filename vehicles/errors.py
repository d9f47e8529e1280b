"""The stack's one exception root and the errors of the vehicle side.

The root lives here, at the bottom of the dependency graph, so that ``vehicles`` and
``sim_bridge`` never import ``mission`` (``mission.errors`` re-exports it). The CLI turns
any ``MissionError`` into one line on stderr and a non-zero exit code.
"""


class MissionError(Exception):
    """Root of every error the stack raises on purpose (user mistakes, refused commands, timeouts)."""


class VehicleConfigError(MissionError):
    """A vehicle was asked to start with settings it cannot have (ids, URLs, limits, parameters)."""


class LinkUrlError(VehicleConfigError):
    """A MAVLink endpoint URL is malformed or cannot be opened."""


class BackendUnavailable(VehicleConfigError):
    """The requested physics backend is unknown or cannot be loaded here."""
