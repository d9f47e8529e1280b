"""Errors of the JSBSim bridge, under the stack's one exception root (in ``vehicles.errors``)."""

from vehicles.errors import VehicleConfigError


class SimulatorError(VehicleConfigError):
    """JSBSim could not load, trim or fly the requested aircraft/state."""
