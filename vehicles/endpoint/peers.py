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


@dataclass
class SteeringOwner:
    """In GUIDED the first controller that steers owns steering until it has been silent for
    ``timeout_s`` (simulated); others' setpoints are refused, counted and announced once each."""

    timeout_s: float
    owner: tuple[int, int] | None = None  # (system, component)
    last_s: float = -1e18
    announced: set = field(default_factory=set)

    def current(self, sim_s: float) -> tuple[int, int] | None:
        if self.owner is not None and sim_s - self.last_s > self.timeout_s:
            self.release()
        return self.owner

    def release(self) -> None:
        self.owner = None
        self.announced.clear()

    def claim(self, sender: tuple[int, int], sim_s: float) -> bool:
        """True if ``sender`` may steer now (it owns, or takes, steering); refreshes its claim."""
        owner = self.current(sim_s)
        if owner is None:
            self.owner = sender
        elif owner != sender:
            return False
        self.last_s = sim_s
        return True

    def first_refusal(self, sender: tuple[int, int]) -> bool:
        """True the first time ``sender`` is refused under the present owner (announce it)."""
        if sender in self.announced:
            return False
        self.announced.add(sender)
        return True

    @staticmethod
    def code(owner: tuple[int, int] | None) -> int:
        """``sysid*256 + compid`` (our CN_STEER_OWNER parameter), 0 for none."""
        return 0 if owner is None else owner[0] * 256 + owner[1]
