"""The zenoh swarm bus: key space, state message, session. Schema: ``docs/reference/bus.md``."""

from mission.bus.config import DEFAULT_ENDPOINT, BusConfig, router_config, session_config
from mission.bus.event import EventMessage, decode_event, encode_event
from mission.bus.inbox import BusStats, Heard, Inbox
from mission.bus.keys import KeySpace
from mission.bus.message import (
    MAX_PAYLOAD_BYTES,
    SCHEMA_VERSION,
    DropReason,
    MessageRejected,
    StateMessage,
    decode,
    encode,
)
from mission.bus.plausible import Plausibility
from mission.bus.session import SwarmBus

__all__ = [
    "DEFAULT_ENDPOINT",
    "MAX_PAYLOAD_BYTES",
    "SCHEMA_VERSION",
    "BusConfig",
    "BusStats",
    "DropReason",
    "EventMessage",
    "Heard",
    "Inbox",
    "KeySpace",
    "MessageRejected",
    "Plausibility",
    "StateMessage",
    "SwarmBus",
    "decode",
    "decode_event",
    "encode",
    "encode_event",
    "router_config",
    "session_config",
]
