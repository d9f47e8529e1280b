"""The mission side's errors under the stack's one root; the CLI turns these into one line and an exit code.

The root itself lives in ``vehicles.errors`` (the bottom of the dependency graph: ``vehicles`` and
``sim_bridge`` never import ``mission``) and is re-exported here.
"""

from vehicles.errors import MissionError  # noqa: F401  (re-exported: the one root)


class ScenarioError(MissionError):
    """A scenario file failed to load or validate. The message names the file, vehicle and key."""


class GraphError(MissionError):
    """The communication graph cannot be built or breaks Assumption 1."""


class InfeasibleError(MissionError):
    """A requested orbit or manoeuvre is outside a vehicle's turn limits."""


class LinkTimeout(MissionError):
    """A vehicle did not answer within the allowed time."""


class LinkLost(MissionError):
    """A vehicle stopped sending heartbeats."""


class WrongVehicle(MissionError):
    """The system at the other end is not the fixed-wing autopilot we expected."""


class DuplicateSystemId(MissionError):
    """Two autopilots answer with the same system id on one link; refusing to fly either."""


class CommandRejected(MissionError):
    """A vehicle answered a command with a result other than ACCEPTED."""

    def __init__(self, command: str, result: int, detail: str = ""):
        self.command = command
        self.result = result
        super().__init__(f"{command} rejected by vehicle (MAV_RESULT {result}){': ' + detail if detail else ''}")


class BusError(MissionError):
    """The zenoh swarm bus could not be opened or used."""


class MessageRejected(BusError):
    """A payload that is not a valid state message; ``reason`` (a ``mission.bus.DropReason``)
    says which rule it broke."""

    def __init__(self, reason, detail: str):
        self.reason = reason
        super().__init__(f"{reason.value}: {detail}")


class SwarmError(MissionError):
    """The swarm could not be started or a member failed."""
