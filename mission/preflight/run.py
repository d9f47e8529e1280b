"""One preflight: gather the facts, run the checks. Shared by `mission preflight` and `mission start`."""

from mission.errors import MissionError
from mission.preflight.checks import Check, go, run_checks
from mission.preflight.gather import gather_bus, gather_vehicle


class PreflightNoGo(MissionError):
    """`mission start` refused to fly: at least one preflight item is a no-go."""


def preflight(
    scenario,
    vehicle_id: int,
    url: str,
    *,
    key: bytes | None = None,
    bus_config=None,
    heartbeat_timeout_s: float = 10.0,
    plan=None,
) -> list[Check]:
    """The go/no-go list for aircraft ``vehicle_id`` of ``scenario`` flying the autopilot at
    ``url``; ``bus_config`` None skips the bus line. Raises ``LinkUrlError`` for a bad URL."""
    vehicle = gather_vehicle(url, vehicle_id, key, heartbeat_timeout_s)
    bus = gather_bus(bus_config, vehicle_id) if bus_config is not None else None
    return run_checks(vehicle, bus, scenario, vehicle_id, plan)


def summary(checks: list[Check], vehicle_id: int) -> str:
    bad = [c.item for c in checks if not c.ok]
    if not bad:
        return f"preflight: GO for aircraft {vehicle_id} ({len(checks)} items)"
    return f"preflight: NO-GO for aircraft {vehicle_id}: {len(bad)} of {len(checks)} items ({', '.join(dict.fromkeys(bad))})"


__all__ = ["PreflightNoGo", "go", "preflight", "summary"]
