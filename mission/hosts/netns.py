"""Hosts as network namespaces on one bridge (root only).

Per run: a random tag; a bridge ``cv<tag>br`` holding the ground address ``10.A.B.254/24``; per
aircraft a namespace ``cnv-<tag>-<id>`` whose ``eth0`` (a veth to the bridge) has ``10.A.B.k``
and whose ``lo`` is up. No default route anywhere in the namespaces, so their traffic can only
reach the subnet. What a run made is written to a state file with its pid before anything is
made; :func:`clean_stale` (called at every setup) removes the objects of runs whose pid is gone
(a crashed or SIGKILLed runner) and namespaces/bridges with our prefix that no live run owns.
"""

from __future__ import annotations

import ipaddress
import json
import os
import random
import re
import subprocess
import tempfile
from pathlib import Path

from mission.hosts.base import Host, Hosts, HostsError

NETNS_PREFIX = "cnv-"
LINK_PREFIX = "cv"
_NETNS_RE = re.compile(r"^cnv-([0-9a-f]{5})-\d+$")
_LINK_RE = re.compile(r"^cv([0-9a-f]{5})(?:br|a\d+)$")
MAX_HOSTS = 253


def _tag_of(name: str) -> str:
    """The run tag in a namespace's or link's name (the names are filtered by these patterns)."""
    m = _NETNS_RE.match(name) or _LINK_RE.match(name)
    return m.group(1) if m else name


def state_dir() -> Path:
    base = Path("/run") if os.access("/run", os.W_OK) else Path(tempfile.gettempdir())
    return base / "circumnav-hosts"


def _ip(*args: str, check: bool = True) -> str:
    proc = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=20)
    if check and proc.returncode != 0:
        raise HostsError(f"ip {' '.join(args)}: {proc.stderr.strip() or f'exit {proc.returncode}'}")
    return proc.stdout


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _netns_names() -> list[str]:
    return [line.split()[0] for line in _ip("netns", "list", check=False).splitlines() if line.strip()]


def _link_names() -> list[str]:
    names = []
    for line in _ip("-o", "link", "show", check=False).splitlines():
        parts = line.split(":")
        if len(parts) > 1:
            names.append(parts[1].strip().split("@")[0])
    return names


def _remove(netns: list[str], links: list[str]) -> None:
    for ns in netns:
        _ip("netns", "delete", ns, check=False)  # takes its end of the veth, and so the pair
    present = set(_link_names())
    for link in links:
        if link in present:
            _ip("link", "delete", link, check=False)


def clean_stale() -> list[str]:
    """Remove hosts left by runs that are no longer alive; returns the tags removed."""
    live_tags, removed = set(), []
    d = state_dir()
    for path in sorted(d.glob("*.json")) if d.is_dir() else []:
        try:
            state = json.loads(path.read_text())
        except (OSError, ValueError):
            path.unlink(missing_ok=True)
            continue
        if _pid_alive(int(state.get("pid", 0))):
            live_tags.add(state.get("tag"))
            continue
        _remove(state.get("netns", []), state.get("links", []))
        path.unlink(missing_ok=True)
        removed.append(state.get("tag"))
    orphan_ns = [n for n in _netns_names() if (m := _NETNS_RE.match(n)) and m.group(1) not in live_tags]
    orphan_links = [n for n in _link_names() if (m := _LINK_RE.match(n)) and m.group(1) not in live_tags]
    if orphan_ns or orphan_links:
        _remove(orphan_ns, orphan_links)
        removed.extend(sorted({_tag_of(n) for n in orphan_ns + orphan_links}))
    return removed


def _free_subnet(rng: random.Random) -> ipaddress.IPv4Network:
    used = []
    for line in _ip("-4", "-o", "addr", "show", check=False).splitlines():
        m = re.search(r"inet (\S+)", line)
        if m:
            used.append(ipaddress.ip_interface(m.group(1)).network)
    for line in _ip("-4", "route", "show", check=False).splitlines():
        word = line.split()[0] if line.split() else ""
        if word and word != "default":
            try:
                used.append(ipaddress.ip_network(word, strict=False))
            except ValueError:
                pass
    for _ in range(200):
        net = ipaddress.IPv4Network(f"10.{rng.randint(200, 250)}.{rng.randint(0, 255)}.0/24")
        if not any(net.overlaps(u) for u in used):
            return net
    raise HostsError("no free 10.x.y.0/24 subnet for the emulated hosts")


class NetnsHosts(Hosts):
    kind = "netns"

    def __init__(self, ids, seed: int | None = None) -> None:
        super().__init__()
        self.ids = list(ids)
        if len(self.ids) > MAX_HOSTS:
            raise HostsError(f"--hosts with namespaces: at most {MAX_HOSTS} aircraft, got {len(self.ids)}")
        self._rng = random.Random(seed)
        self.tag = f"{self._rng.getrandbits(20):05x}"
        self.bridge = f"{LINK_PREFIX}{self.tag}br"
        self.netns = [f"{NETNS_PREFIX}{self.tag}-{i}" for i in self.ids]
        self.links = [f"{LINK_PREFIX}{self.tag}a{k}" for k in range(len(self.ids))] + [self.bridge]
        self.state_path = state_dir() / f"{self.tag}.json"
        self.subnet: ipaddress.IPv4Network | None = None
        self.ground_address = ""

    @staticmethod
    def available() -> bool:
        try:
            return subprocess.run(["ip", "netns", "list"], capture_output=True, timeout=10).returncode == 0
        except (OSError, subprocess.TimeoutExpired):
            return False

    def setup(self) -> NetnsHosts:
        clean_stale()
        self.subnet = _free_subnet(self._rng)
        addrs = list(self.subnet.hosts())
        self.ground_address = str(addrs[-1])
        self.state_path.parent.mkdir(parents=True, exist_ok=True)
        self.state_path.write_text(
            json.dumps({"pid": os.getpid(), "tag": self.tag, "netns": self.netns, "links": self.links})
        )
        try:
            _ip("link", "add", "name", self.bridge, "type", "bridge")
            _ip("addr", "add", f"{self.ground_address}/{self.subnet.prefixlen}", "dev", self.bridge)
            _ip("link", "set", self.bridge, "up")
            for k, (i, ns) in enumerate(zip(self.ids, self.netns, strict=True)):
                outer, inner = f"{LINK_PREFIX}{self.tag}a{k}", f"{LINK_PREFIX}{self.tag}b{k}"
                address = str(addrs[k])
                _ip("netns", "add", ns)
                _ip("link", "add", outer, "type", "veth", "peer", "name", inner)
                _ip("link", "set", inner, "netns", ns)
                _ip("link", "set", outer, "master", self.bridge)
                _ip("link", "set", outer, "up")
                _ip("-n", ns, "link", "set", inner, "name", "eth0")
                _ip("-n", ns, "addr", "add", f"{address}/{self.subnet.prefixlen}", "dev", "eth0")
                _ip("-n", ns, "link", "set", "eth0", "up")
                _ip("-n", ns, "link", "set", "lo", "up")
                self.hosts[i] = Host(i, address, ns)
        except BaseException:
            self.remove()
            raise
        return self

    def remove(self) -> None:
        _remove(self.netns, self.links)
        self.state_path.unlink(missing_ok=True)
        self.hosts = {}

    def describe(self) -> str:
        return f"network namespaces on bridge {self.bridge} ({self.subnet}): " + super().describe()
