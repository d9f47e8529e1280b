"""Emulated hosts on this machine (network namespaces on a bridge, or loopback addresses)."""

from __future__ import annotations

import os

from mission.hosts.base import Host, Hosts, HostsError
from mission.hosts.loopback import LoopbackHosts
from mission.hosts.netns import NetnsHosts, clean_stale


def make_hosts(ids, kind: str = "auto") -> Hosts:
    """``auto``: network namespaces when root and ``ip`` works, else loopback addresses."""
    if kind == "auto":
        kind = "netns" if os.geteuid() == 0 and NetnsHosts.available() else "loopback"
    if kind == "netns":
        return NetnsHosts(ids)
    if kind == "loopback":
        return LoopbackHosts(ids)
    raise HostsError(f"unknown host kind {kind!r} (auto, netns, loopback)")


__all__ = ["Host", "Hosts", "HostsError", "LoopbackHosts", "NetnsHosts", "clean_stale", "make_hosts"]
