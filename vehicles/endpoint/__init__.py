"""The vehicle-side MAVLink endpoint: ArduPlane 4.6 as its own source has it (every behaviour
with its source and test: docs/reference/arduplane.md), one module per concern:

- :mod:`.core` — ``VehicleEndpoint``: state, modes, steering, what the handlers call
- :mod:`.serving` — the serve/advance cycle and each link's send/receive side (mixins)
- :mod:`.loop` — ``serve_many`` and the one-``select`` serve loop for one or many vehicles
- :mod:`.messages` — one handler per message it acts on (attitude mask rules included)
- :mod:`.commands` — the command table: one handler per MAV_CMD -> ACK result + follow-up
- :mod:`.modes` — ArduPlane modes and arming results
- :mod:`.guided` — the GUIDED target, its radius and direction, forced attitude timers
- :mod:`.navigation` — wings level, CIRCLE, loiter about a centre, GUIDED's own navigation
- :mod:`.checks` — the periodic fence and failsafe checks (mixin) acting on :mod:`.safety`
- :mod:`.safety` — the geofence test and ArduPlane's RC/GCS failsafe state machine (pure)
- :mod:`.params` — the parameter table (ArduPlane's, plus our ``CN_*`` unless strict)
- :mod:`.streams` — telemetry stream scheduling per link
- :mod:`.telemetry` — pure encoders: state in, MAVLink message out
- :mod:`.peers` — duplicate autopilots, addressing, the signing policy, steering ownership

ArduPlane's numbers and rules shared with the agent and preflight live in :mod:`vehicles.arduplane`.
"""

from .core import VehicleEndpoint
from .loop import serve_many

__all__ = ["VehicleEndpoint", "serve_many"]
