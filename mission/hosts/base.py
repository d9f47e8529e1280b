"""Emulated hosts for `mission swarm --hosts`: where each aircraft's router, agent and vehicle run.

Two kinds behind one interface (docs/guides/hosts-and-faults.md#faults):
- :class:`~mission.hosts.netns.NetnsHosts` (root): one network namespace per aircraft, joined by
  one bridge on one small subnet made for the run; no default route, so nothing leaves it.
- :class:`~mission.hosts.loopback.LoopbackHosts` (anyone): one loopback address 127.0.0.x per
  aircraft, so the same code path runs unprivileged.

Both give each host an address and a command prefix that runs a program on it, and one address
on the "ground" side (the run's own processes: orchestrator, link emulator).
"""

from __future__ import annotations

from dataclasses import dataclass

from mission.errors import MissionError


class HostsError(MissionError):
    """Emulated hosts could not be set up (or cleaned up)."""


@dataclass(frozen=True)
class Host:
    """One aircraft's host: ``address`` (IPv4) and ``netns`` (None on loopback hosts)."""

    aircraft_id: int
    address: str
    netns: str | None = None

    def command(self, argv: list[str]) -> list[str]:
        """``argv`` as run on this host."""
        return argv if self.netns is None else ["ip", "netns", "exec", self.netns, *argv]


class Hosts:
    """A set of hosts; a context manager that removes what it made."""

    kind = "none"
    ground_address = "127.0.0.1"

    def __init__(self) -> None:
        self.hosts: dict[int, Host] = {}

    def __getitem__(self, aircraft_id: int) -> Host:
        return self.hosts[aircraft_id]

    def setup(self) -> Hosts:
        return self

    def remove(self) -> None:
        pass

    def __enter__(self) -> Hosts:
        return self.setup()

    def __exit__(self, *exc) -> None:
        self.remove()

    def describe(self) -> str:
        return ", ".join(f"{h.aircraft_id}@{h.address}" for h in self.hosts.values())
