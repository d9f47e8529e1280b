"""The autopilots a vehicle endpoint can be, one profile object each: ``make_endpoint(autopilot, ...)``.

``arduplane``: ArduPlane 4.6 (:class:`vehicles.endpoint.VehicleEndpoint`, its ``profile``
"arduplane" or "strict"); ``px4``: a PX4 fixed-wing (:class:`vehicles.px4.Px4Endpoint`). See
``docs/reference/arduplane.md`` and ``docs/reference/px4.md``.
"""

from vehicles.errors import VehicleConfigError

AUTOPILOTS = ("arduplane", "px4")
DEFAULT_INITIAL_MODE = {"arduplane": "FBWA", "px4": "STABILIZED"}


def endpoint_class(autopilot: str):
    if autopilot == "arduplane":
        from vehicles.endpoint import VehicleEndpoint

        return VehicleEndpoint
    if autopilot == "px4":
        from vehicles.px4.endpoint import Px4Endpoint

        return Px4Endpoint
    raise VehicleConfigError(f"autopilot {autopilot!r}: choose from {', '.join(AUTOPILOTS)}")


def mode_names(autopilot: str) -> tuple[str, ...]:
    """The mode names a vehicle of ``autopilot`` takes (``--initial-mode``)."""
    if autopilot == "px4":
        from vehicles.px4.facts import MODES
    else:
        from vehicles.mavlink_profile import MODES
    return tuple(MODES)


def make_endpoint(autopilot: str, backend, **kw):
    """The endpoint of ``autopilot`` around ``backend`` (keywords as ``VehicleEndpoint``'s;
    ``initial_params`` in that autopilot's parameter names)."""
    return endpoint_class(autopilot)(backend, **kw)
