"""What a preflight found on the aircraft and on the bus: plain records, no behaviour."""

from dataclasses import dataclass, field


@dataclass(frozen=True)
class VehicleFacts:
    """The autopilot as seen over its MAVLink link. None = not seen / not read."""

    url: str
    system_id: int | None = None  # the autopilot that answered (HEARTBEAT source system)
    other_systems: tuple[int, ...] = ()  # other autopilots heard on the link
    mav_type: int | None = None  # HEARTBEAT.type (MAV_TYPE)
    autopilot: int | None = None  # HEARTBEAT.autopilot (MAV_AUTOPILOT)
    flight_sw_version: int | None = None  # AUTOPILOT_VERSION: major<<24 | minor<<16 | patch<<8 | type
    params: dict[str, float] = field(default_factory=dict)  # the parameters that answered
    params_asked: tuple[str, ...] = ()
    gps_fix_type: int | None = None  # GPS_RAW_INT.fix_type (GPS_FIX_TYPE, 3 = 3D)
    gps_satellites: int | None = None
    home: tuple[float, float, float] | None = None  # HOME_POSITION lat_deg, lon_deg, alt_m (AMSL)
    frames_signed: bool | None = None  # every autopilot frame carried a MAVLink 2 signature
    unsigned_command_answered: bool | None = None  # an unsigned COMMAND_LONG got a COMMAND_ACK
    bad_signatures: int = 0  # frames that failed our key's signature check
    key_given: bool = False
    note: str = ""  # why little was read (no heartbeat, wrong key ...)


@dataclass(frozen=True)
class BusFacts:
    """The swarm bus as seen by an observer session (no presence of its own)."""

    where: str  # endpoints and swarm name, for messages
    reachable: bool
    error: str = ""
    alive_ids: frozenset[int] = frozenset()
