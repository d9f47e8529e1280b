"""Backend factory: the name given on the command line -> a ``PhysicsBackend``."""

import importlib

from mission.errors import MissionError
from vehicles.backend import InitialState, PhysicsBackend

BACKENDS = ("mock", "jsbsim")


class BackendUnavailable(MissionError):
    """The requested physics backend is unknown or cannot be loaded here."""


def make_backend(name: str, initial: InitialState, **opts) -> PhysicsBackend:
    """Build backend ``name`` ("mock" | "jsbsim") at ``initial``; ``opts`` go to its constructor."""
    if name == "mock":
        from vehicles.mock import MockBackend

        return MockBackend(initial, **opts)
    if name == "jsbsim":
        try:
            module = importlib.import_module("sim_bridge.backend")
        except ImportError as exc:
            raise BackendUnavailable(
                f"backend 'jsbsim' is not available: cannot import sim_bridge.backend ({exc})"
            ) from exc
        cls = getattr(module, "JSBSimBackend", None)
        if cls is None:
            raise BackendUnavailable("backend 'jsbsim' is not available: sim_bridge.backend has no JSBSimBackend")
        return cls(initial, **opts)
    raise BackendUnavailable(f"unknown backend {name!r} (choose from {', '.join(BACKENDS)})")
