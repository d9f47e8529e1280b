"""Who is talking to the vehicle: a second autopilot with our system id, and the signing policy.

A peer (link, source address) that once claimed to be an autopilot with our system id is
refused from then on (ArduPilot warns about a duplicate SYSID; we also stop listening to it).
Companion computers and ground stations may share our system id: only autopilots may not.
"""

from dataclasses import dataclass, field

from vehicles.mavlink_profile import AUTOPILOT_COMPONENT
from vehicles.mavlink_profile import mavlink as M

# Sender types that are not autopilots: they may share our system id (companion computers).
NON_VEHICLE_TYPES = frozenset({M.MAV_TYPE_GCS, M.MAV_TYPE_ONBOARD_CONTROLLER, M.MAV_TYPE_GENERIC})
# With signing on, ArduPilot accepts only RADIO_STATUS unsigned (a radio cannot sign).
UNSIGNED_ALLOWED = frozenset({M.MAVLINK_MSG_ID_RADIO_STATUS})


def claims_our_id(msg, system_id: int) -> bool:
    """True if ``msg`` comes from another autopilot that uses ``system_id``."""
    if msg.get_srcSystem() != system_id:
        return False
    if msg.get_srcComponent() == AUTOPILOT_COMPONENT:
        return True
    return (
        msg.get_type() == "HEARTBEAT" and msg.type not in NON_VEHICLE_TYPES and msg.autopilot != M.MAV_AUTOPILOT_INVALID
    )


@dataclass
class PeerBook:
    system_id: int
    refused: set[tuple[int, tuple]] = field(default_factory=set)  # (link index, address)

    def is_refused(self, link_index: int, peer) -> bool:
        return (link_index, peer) in self.refused

    def refuse_if_duplicate(self, link_index: int, peer, msg) -> bool:
        """Refuse ``peer`` from now on if ``msg`` shows it is a second autopilot with our id."""
        if not claims_our_id(msg, self.system_id):
            return False
        self.refused.add((link_index, peer))
        return True


def addressed_to_us(msg, system_id: int) -> bool:
    """A message with a target must name us (or broadcast 0) and our autopilot component."""
    if getattr(msg, "target_system", 0) not in (0, system_id):
        return False
    return getattr(msg, "target_component", 0) in (0, AUTOPILOT_COMPONENT)
