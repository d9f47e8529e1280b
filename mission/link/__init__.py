"""The agent's vehicle link: one small interface (``VehicleLink``) and its MAVLink implementation."""

from mission.errors import DuplicateSystemId, WrongVehicle
from mission.link.base import VehicleInfo, VehicleLink, VehicleState
from mission.link.frames import EnuFrame
from mission.link.mavlink_link import MavlinkVehicleLink

__all__ = [
    "DuplicateSystemId",
    "EnuFrame",
    "MavlinkVehicleLink",
    "VehicleInfo",
    "VehicleLink",
    "VehicleState",
    "WrongVehicle",
]
