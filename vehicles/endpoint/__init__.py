"""The vehicle-side MAVLink endpoint (SPEC §6, §11), one module per concern:

- :mod:`.core` — ``VehicleEndpoint`` (the loop, message dispatch) and ``serve_many``
- :mod:`.messages` — one handler per message it acts on (commands go on to the command table)
- :mod:`.modes` — ArduPlane modes and arming results
- :mod:`.commands` — the command table: one handler per MAV_CMD -> ACK result + follow-up
- :mod:`.params` — the parameter table with bounds and cross-checks
- :mod:`.streams` — telemetry stream scheduling per link
- :mod:`.telemetry` — pure encoders: state in, MAVLink message out
- :mod:`.peers` — duplicate autopilots, addressing, the signing policy, steering ownership
- :mod:`.safety` — the geofence test and the failsafe ladder (pure)
- :mod:`.navigation` — wings level, CIRCLE, loiter about a centre (LOITER/RTL/timeout)
"""

from .core import VehicleEndpoint
from .loop import serve_many

__all__ = ["VehicleEndpoint", "serve_many"]
