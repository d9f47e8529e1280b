"""`mission preflight`: go/no-go of one aircraft's autopilot and bus against its scenario.

``facts`` holds what was found (plain records), ``checks`` turns facts + scenario into the
go/no-go list (pure functions, no I/O), ``gather`` talks MAVLink and zenoh to fill the facts.
"""

from mission.preflight.checks import Check, run_checks
from mission.preflight.facts import BusFacts, VehicleFacts

__all__ = ["BusFacts", "Check", "VehicleFacts", "run_checks"]
