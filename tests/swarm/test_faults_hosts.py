"""Full stack across emulated hosts (`mission swarm --hosts`): one router per aircraft, bad links,
and a fault schedule; each judged from the summary JSON the command prints (measured from the
flight logs). Network namespaces when the tests run as root, else 127.0.0.x addresses.

Time scale 3: Case 1 (turn rates ~1.4 rad/s, 50 m/s on a 36 m circle) misses too many control
ticks at 4-5x on a loaded 2-core machine. Bounds on re-selection are the agents' own design
figures in vehicle seconds: a silent neighbour is dropped by the 1.5 s stale timeout (or sooner,
when its liveliness token goes: zenoh's lease, 1 s, is wall time, 3 vehicle seconds at 3x), then
the 0.25 s hold-down, then the next tick; plus 0.2 s for ticks a starved agent skips: 2 s, the issue's bound.
"""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from mission.agent.core import HOLDDOWN_S, STALE_TIMEOUT_S
from mission.hosts.netns import LINK_PREFIX, NETNS_PREFIX
from tests.processes import run_cli

pytestmark = [pytest.mark.integration, pytest.mark.slow]
CONFIG = Path(__file__).resolve().parents[2] / "config"
K = 3
STALE_S, TICK_S = STALE_TIMEOUT_S, 0.05
RESELECT_S = STALE_S + HOLDDOWN_S + 5 * TICK_S
assert RESELECT_S <= 2.0


def _swarm(tmp_path, duration, *extra, timeout=420):
    out = tmp_path / "summary.json"
    cmd = [sys.executable, "-m", "mission.cli", "swarm", str(CONFIG / "case1.toml"), "--hosts"]
    cmd += ["--roll-rate", "1000", "--time-scale", str(K), "--duration", str(duration)]
    cmd += ["--log-dir", str(tmp_path / "logs"), "--json", str(out), *extra]
    proc = run_cli(cmd, timeout=timeout, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    err = proc.stderr
    assert proc.returncode in (0, 1), err.decode()[-2000:]
    summary = json.loads(out.read_text())
    # Exit 1 means "flew, but not every aircraft converged": the tests judge the summary themselves.
    assert proc.returncode == (0 if summary["converged"] else 1), err.decode()[-2000:]
    return summary, err.decode()


def _fault(summary, action):
    return next(f for f in summary["faults"] if f["action"] == action)


def _no_hosts_left(err: str) -> None:
    """This run's namespaces are gone (others', of a test session running alongside, may exist)."""
    if os.geteuid() == 0:
        m = re.search(rf"on bridge {LINK_PREFIX}([0-9a-f]+)br ", err)
        assert m, "the run did not say which namespaces it made"
        listing = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
        assert f"{NETNS_PREFIX}{m.group(1)}-" not in listing


def test_case1_converges_over_lossy_delayed_links(tmp_path):
    summary, err = _swarm(tmp_path, 100, "--link", "loss=0.2,delay_ms=50,jitter_ms=20", "--seed", "1")
    assert summary["converged"], summary
    # The link emulator's own counters: the impairment was real.
    relay = (tmp_path / "logs" / "linkemu.stderr").read_text()
    totals = json.loads(relay.strip().splitlines()[-1].split("linkemu: ", 1)[1])
    assert sum(p["lost"] for p in totals.values()) > 0 and sum(p["passed"] for p in totals.values()) > 1000
    _no_hosts_left(err)


def test_partitioned_follower_fails_safe_and_rejoins(tmp_path):
    summary, err = _swarm(tmp_path, 120, "--fault", "20:partition:4:10")
    f = _fault(summary, "partition")
    assert f["loiter_after_s"] is not None and f["loiter_after_s"] <= RESELECT_S, f
    if f["in_neighbours"]:
        assert f["reselected_after_s"] is not None and f["reselected_after_s"] <= RESELECT_S, f
    assert f["rejoined"] and f["reconverged_after_s"] is not None, f
    assert summary["converged"] and not summary["lost"], summary
    # It held an orbit, never wings-level: the safe-hold event is in its own log.
    log = "".join(p.read_text() for p in sorted((tmp_path / "logs").glob("agent-4-*.jsonl")))
    assert "safe hold: orbiting in place" in log and "safe hold ended" in log
    _no_hosts_left(err)


def test_long_partition_hands_the_follower_over_to_its_autopilot(tmp_path):
    # Cut off for 60 s: the agent orbits for its 30 s hold timeout, then stops its setpoints; the
    # vehicle (ArduPlane's GUIDED timeout) flies to its GUIDED target 3 s later, the agent's
    # orbit about the target (its DO_REPOSITION), and no failsafe follows: ArduPlane has none for
    # lost setpoints (docs/reference/arduplane.md). After the heal the agent steers again.
    summary, err = _swarm(tmp_path, 85, "--fault", "10:partition:4:60")
    log = "".join(p.read_text() for p in sorted((tmp_path / "logs").glob("agent-4-*.jsonl")))
    events = [json.loads(line)["event"] for line in log.splitlines() if '"event"' in line]
    order = [
        next(k for k, e in enumerate(events) if e.startswith(prefix))
        for prefix in (
            "GUIDED target (the autopilot's hold",
            "safe hold: orbiting in place",
            "safe hold: no valid out-neighbour for 30 s; handing over",
            "vehicle says: No attitude for 3 s: loitering at GUIDED target",
        )
    ]
    assert order == sorted(order), events
    assert not any("Failsafe" in e for e in events), events
    assert not summary["lost"], summary
    _no_hosts_left(err)


def test_router_restart_resumes_and_a_lost_vehicle_is_reported(tmp_path):
    summary, err = _swarm(tmp_path, 130, "--fault", "15:restart-router:4", "--fault", "30:kill-vehicle:5")
    restart = _fault(summary, "restart-router")
    assert restart["rejoined"] and restart["rejoined_after_s"] is not None and restart["rejoined_after_s"] <= 2.0
    if restart["in_neighbours"]:
        assert restart["reselected_after_s"] is not None and restart["reselected_after_s"] <= RESELECT_S, restart
    lost = _fault(summary, "kill-vehicle")
    assert lost["rejoined"] is False
    assert [x["id"] for x in summary["lost"]] == [5] and summary["lost"][0]["why"] == "vehicle link lost"
    # The four still flying end on their circles. Judged in a 2% band, not the summary's 1%
    # verdict: with six extra routers on a loaded 2-core machine some agents miss a fifth of their
    # ticks, and the 50 m/s aircraft of Case 1 then wanders ~1% now and then (no fault involved).
    for v in summary["vehicles"]:
        if v["id"] != 5:
            assert abs(v["radius_final"] - v["radius_expected"]) <= 0.02 * v["radius_expected"], v
            assert abs(v["turn_rate_final"] - v["turn_rate_expected"]) <= 0.02 * abs(v["turn_rate_expected"]), v
    agent5 = (tmp_path / "logs" / "agent-5.stderr").read_text()
    assert "vehicle link lost" in agent5 and "retrying" in agent5
    _no_hosts_left(err)


@pytest.mark.parametrize("fault", ["15:kill-agent:4", "15:stop-agent:4:6"])
def test_agent_fault_vehicle_loiters_at_3_s_and_in_neighbours_reselect(tmp_path, fault):
    summary, err = _swarm(tmp_path, 80, "--fault", fault)
    f = summary["faults"][0]
    assert f["loiter_after_s"] is not None and 2.8 <= f["loiter_after_s"] <= 3.6, f
    if f["in_neighbours"]:
        assert f["reselected_after_s"] is not None and f["reselected_after_s"] <= RESELECT_S, f
    if f["action"] == "stop-agent":
        assert f["presence_ended_after_wall_s"] is not None and f["presence_ended_after_wall_s"] <= 2.0, f
        assert f["rejoined"], f
    else:
        assert [x["id"] for x in summary["lost"]] == [4]
    _no_hosts_left(err)
