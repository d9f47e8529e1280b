"""Link emulation between emulated hosts (docs/guides/hosts-and-faults.md#faults): loss and delay per message,
partitions."""

from mission.linkemu.relay import Relay, RelayThread, Route
from mission.linkemu.spec import LinkSpec, LinkSpecError, parse_link_spec

__all__ = ["LinkSpec", "LinkSpecError", "Relay", "RelayThread", "Route", "parse_link_spec"]
