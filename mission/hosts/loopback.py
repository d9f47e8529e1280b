"""Hosts as loopback addresses: aircraft k of the scenario (in file order) at 127.0.0.(k+2);
127.0.0.1 is the ground side. Linux routes all of 127.0.0.0/8 to ``lo``, so nothing is set up."""

from __future__ import annotations

from mission.hosts.base import Host, Hosts, HostsError

MAX_HOSTS = 250


class LoopbackHosts(Hosts):
    kind = "loopback"
    ground_address = "127.0.0.1"

    def __init__(self, ids) -> None:
        super().__init__()
        ids = list(ids)
        if len(ids) > MAX_HOSTS:
            raise HostsError(f"--hosts on loopback: at most {MAX_HOSTS} aircraft, got {len(ids)}")
        self.hosts = {i: Host(i, f"127.0.0.{k + 2}") for k, i in enumerate(ids)}
