"""The MAVLink vehicle link with every packet in and out teed into a ``.tlog`` on the vehicle's clock.

A thin adapter over :class:`mission.link.mavlink_link.MavlinkVehicleLink` (its receive and send
hooks), until that link offers a public message hook. The stamps come from :class:`LinkClock`:
the vehicle's time as this link hears it, so the agent's log and the vehicle's own log of one
flight share one clock (``vehicles.tlog``).
"""

from __future__ import annotations

import time

from mission.link.mavlink_link import MavlinkVehicleLink
from vehicles.tlog import TlogWriter, VehicleClock


class LinkClock(VehicleClock):
    """Vehicle time heard on a link: the latest ``time_boot_ms`` of the vehicle ``system_id``.

    The epoch (Unix time of the vehicle's boot) is taken from its SYSTEM_TIME
    (``time_unix_usec - time_boot_ms``), the autopilot's own answer; until one arrives it is
    estimated from the wall clock where ``time_boot_ms`` was first heard, so stamps run on
    without a jump. Before the vehicle is heard at all, stamps stay at the link's start.
    """

    def __init__(self, system_id: int):
        self.system_id = system_id
        self._boot_ms = 0
        self._heard = False
        self._epoch_known = False
        super().__init__(self._vehicle_s, epoch_s=time.time())

    def _vehicle_s(self) -> float:
        return self._boot_ms / 1000.0

    def heard(self, msg) -> None:
        """Take the vehicle's time from ``msg`` if it carries it (cheap: called per message)."""
        boot_ms = getattr(msg, "time_boot_ms", None)
        if boot_ms is None or msg.get_srcSystem() != self.system_id:
            return
        if msg.get_type() == "SYSTEM_TIME" and msg.time_unix_usec > 0:
            self.set_epoch(msg.time_unix_usec / 1e6 - boot_ms / 1000.0)
            self._epoch_known = True
        elif not self._heard and not self._epoch_known:
            self.set_epoch(time.time() - boot_ms / 1000.0)
        self._heard = True
        self._boot_ms = boot_ms


class TloggedVehicleLink(MavlinkVehicleLink):
    """``MavlinkVehicleLink`` that writes the raw packets it receives and sends to ``tlog``.

    Give the writer ``clock=link_clock`` (a :class:`LinkClock` for the same system id) to stamp
    the log on the vehicle's clock; this link feeds that clock every message it receives.
    """

    def __init__(self, *args, tlog: TlogWriter | None = None, **kwargs):
        self.tlog = tlog
        clock = tlog.clock if tlog is not None else None
        self._clock = clock if isinstance(clock, LinkClock) else None
        super().__init__(*args, **kwargs)

    def _on_received(self, received: list) -> None:
        if received:
            if self._clock is not None:
                for msg, _ in received:
                    self._clock.heard(msg)
            if self.tlog is not None:
                self.tlog.write_many([msg for msg, _ in received])  # one write per datagram
        super()._on_received(received)

    def _send(self, msg) -> None:
        super()._send(msg)
        if self.tlog is not None:
            self.tlog.write(msg)


def agent_tlog(path, system_id: int) -> TlogWriter:
    """The agent's .tlog at ``path`` (``FlightLog.tlog_path``), stamped on vehicle ``system_id``'s
    clock as a :class:`TloggedVehicleLink` given it hears it."""
    from mission.agent.flightlog import open_agent_tlog

    return open_agent_tlog(path, LinkClock(system_id))
