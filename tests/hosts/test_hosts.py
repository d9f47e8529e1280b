"""Emulated hosts: loopback addresses, and network namespaces on a bridge (root only): made,
reachable from each other and from the ground side only, removed at the end, and stale ones of a
dead run removed at the next start."""

import json
import os
import subprocess
import sys

import pytest

from mission.hosts import LoopbackHosts, NetnsHosts, clean_stale, make_hosts
from mission.hosts.netns import state_dir

ROOT = os.geteuid() == 0 and NetnsHosts.available()
needs_root = pytest.mark.skipif(not ROOT, reason="network namespaces need root and `ip`")
SERVE = (
    "import socket,sys; s=socket.create_server((sys.argv[1], 0)); print(s.getsockname()[1], flush=True); "
    "c,_=s.accept(); c.sendall(b'hi')"
)
CONNECT = "import socket,sys; print(socket.create_connection((sys.argv[1], int(sys.argv[2])), timeout=3).recv(2))"


def _netns():
    return subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout


def test_loopback_hosts_are_distinct_127_addresses():
    hosts = LoopbackHosts([4, 2, 9])
    assert [hosts[i].address for i in (4, 2, 9)] == ["127.0.0.2", "127.0.0.3", "127.0.0.4"]
    assert hosts[2].command(["x"]) == ["x"]
    if not ROOT:
        assert make_hosts([1], "auto").kind == "loopback"


@needs_root
@pytest.mark.integration
def test_namespaces_reach_each_other_and_nothing_else_and_are_removed():
    with make_hosts([1, 2], "netns") as hosts:
        names = [hosts[1].netns, hosts[2].netns]
        assert all(n in _netns() for n in names)
        server = subprocess.Popen(
            hosts[2].command([sys.executable, "-c", SERVE, hosts[2].address]), stdout=subprocess.PIPE, text=True
        )
        port = server.stdout.readline().strip()
        got = subprocess.run(
            hosts[1].command([sys.executable, "-c", CONNECT, hosts[2].address, port]),
            capture_output=True,
            text=True,
            timeout=20,
        )
        server.wait(10)
        assert got.stdout.strip() == "b'hi'"
        routes = subprocess.run(hosts[1].command(["ip", "route"]), capture_output=True, text=True).stdout
        assert "default" not in routes and str(hosts.subnet) in routes
        outside = subprocess.run(
            hosts[1].command(
                [sys.executable, "-c", "import socket; socket.create_connection(('192.0.2.1', 9), timeout=1)"]
            ),
            capture_output=True,
            text=True,
            timeout=20,
        )
        assert outside.returncode != 0 and "unreachable" in outside.stderr
    assert not any(n in _netns() for n in names)
    assert hosts.bridge not in subprocess.run(["ip", "-o", "link"], capture_output=True, text=True).stdout


@needs_root
@pytest.mark.integration
def test_stale_hosts_of_a_dead_run_are_cleaned_at_the_next_start():
    # Arrange: a run that "crashed": its namespaces are there, its state file names a dead pid.
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = NetnsHosts([7]).setup()
    state = json.loads(stale.state_path.read_text())
    stale.state_path.write_text(json.dumps({**state, "pid": dead.pid}))
    assert stale.netns[0] in _netns()
    # Act: the next run starts.
    removed = clean_stale()
    # Assert
    assert stale.tag in removed
    assert stale.netns[0] not in _netns() and not stale.state_path.exists()
    assert not list(state_dir().glob(f"{stale.tag}*"))
