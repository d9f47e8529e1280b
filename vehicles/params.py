"""The vehicle's parameter table (PARAM protocol). Names follow ArduPlane where it has one.

ArduPilot sends integer parameters as their value cast to float with an integer type; we do
the same so ground stations decode them the ArduPilot way.
"""

from dataclasses import dataclass

from vehicles.mavlink_profile import DATA_STREAMS, mavlink

REAL32 = mavlink.MAV_PARAM_TYPE_REAL32
INT16 = mavlink.MAV_PARAM_TYPE_INT16
INT8 = mavlink.MAV_PARAM_TYPE_INT8


@dataclass(frozen=True)
class ParamSpec:
    name: str  # at most 16 characters
    type: int  # MAV_PARAM_TYPE
    minimum: float
    maximum: float
    read_only: bool = False
    doc: str = ""


def param_specs(n_links: int) -> tuple[ParamSpec, ...]:
    """Every parameter the vehicle has, in PARAM_REQUEST_LIST order."""
    specs = [
        ParamSpec("SYSID_THISMAV", INT16, 1, 250, read_only=True, doc="system id (the aircraft id)"),
        ParamSpec("ROLL_LIM_LFT_DEG", REAL32, 1, 89.5, doc="physical bank limit, left (deg)"),
        ParamSpec("ROLL_LIM_RGT_DEG", REAL32, 1, 89.5, doc="physical bank limit, right (deg)"),
        ParamSpec("AIRSPEED_CRUISE", REAL32, 0.1, 200, doc="target airspeed (m/s)"),
        ParamSpec("AIRSPEED_MIN", REAL32, 0.1, 200, doc="lowest airspeed GUIDED_CHANGE_SPEED accepts (m/s)"),
        ParamSpec("AIRSPEED_MAX", REAL32, 0.1, 200, doc="highest airspeed GUIDED_CHANGE_SPEED accepts (m/s)"),
        ParamSpec("WP_LOITER_RAD", REAL32, 1, 32767, doc="loiter radius (m)"),
    ]
    for n in range(n_links):
        for _stream, (suffix, _ids) in sorted(DATA_STREAMS.items()):
            specs.append(ParamSpec(f"SR{n}_{suffix}", INT8, 0, 50, doc=f"link {n} stream rate (Hz)"))
    return tuple(specs)
