"""The MAVLink vehicle link with every packet in and out teed into a ``.tlog``.

A thin adapter over :class:`mission.link.mavlink_link.MavlinkVehicleLink` (its receive and send
hooks), until that link offers a public message hook.
"""

from __future__ import annotations

from mission.agent.flightlog import TlogWriter
from mission.link.mavlink_link import MavlinkVehicleLink


class TloggedVehicleLink(MavlinkVehicleLink):
    """``MavlinkVehicleLink`` that writes the raw packets it receives and sends to ``tlog``."""

    def __init__(self, *args, tlog: TlogWriter | None = None, **kwargs):
        self.tlog = tlog
        super().__init__(*args, **kwargs)

    def _on_received(self, received: list) -> None:
        if self.tlog is not None and received:
            self.tlog.write_many([msg for msg, _ in received])  # one write per datagram
        super()._on_received(received)

    def _send(self, msg) -> None:
        super()._send(msg)
        if self.tlog is not None:
            self.tlog.write(msg)
