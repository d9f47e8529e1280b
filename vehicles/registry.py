"""The physics backends by name: the one list the CLI's ``--backend`` choices read.

Each entry names the module and class that implement ``vehicles.backend.PhysicsBackend``; the
module is imported only when that backend is built (JSBSim is a heavy, optional import). A new
backend is one line here.
"""

import importlib

from vehicles.backend import InitialState, PhysicsBackend
from vehicles.errors import BackendUnavailable

# The mock's roll-rate limit (deg/s), here so the CLI can show it without importing numpy. 90 is
# what `mission vehicle` and `mission swarm` have always flown (their default) and what the link
# tests measure against; the mock class used to default to 60, which only direct constructions
# (benchmarks) saw. One value now, for both.
MOCK_ROLL_RATE_DPS = 90.0

BACKENDS: dict[str, tuple[str, str]] = {
    "mock": ("vehicles.mock", "MockBackend"),
    "jsbsim": ("sim_bridge.backend", "JSBSimBackend"),
}


def backend_names() -> list[str]:
    """Names for ``--backend`` (``mission vehicle``, ``mission swarm``)."""
    return list(BACKENDS)


def make_backend(name: str, initial: InitialState, **opts) -> PhysicsBackend:
    """Build backend ``name`` at ``initial``; ``opts`` go to its constructor."""
    try:
        module_name, class_name = BACKENDS[name]
    except KeyError:
        raise BackendUnavailable(f"unknown backend {name!r} (choose from {', '.join(BACKENDS)})") from None
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise BackendUnavailable(f"backend {name!r} is not available: cannot import {module_name} ({exc})") from exc
    cls = getattr(module, class_name, None)
    if cls is None:
        raise BackendUnavailable(f"backend {name!r} is not available: {module_name} has no {class_name}")
    return cls(initial, **opts)
