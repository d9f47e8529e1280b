"""Full stack: router, mock vehicles and agents as real processes on 127.0.0.1, real zenoh.

Readiness comes from the processes' own announcements and liveliness, never from a sleep.
The paper's toy cases need a fast roll (1000 deg/s). Time scale 3 for the runs that must converge:
Case 1's 50 m/s aircraft on 13-36 m circles turn at 1.4 rad/s, and at 5x a noisy 2-core CI machine
starves an agent or a vehicle process for a few ticks now and then (0.2 s without setpoints is a 1%
radius dip at these rates; seen in CI as a run that missed the 1% band). 5x where only a verdict
of "not converged" is checked.
"""

import collections
import os
import signal
import time
from pathlib import Path

import msgspec
import pytest
import zenoh

from mission.agent.flightlog import latest_log, read_flight_log
from mission.bus import encode
from mission.plan import build_plan
from mission.report.summary import load_tracks, swarm_summary
from mission.scenario import load_scenario
from mission.sim.run import simulate
from mission.swarm.run import Swarm, SwarmOptions

pytestmark = [pytest.mark.integration, pytest.mark.slow]
CONFIG = Path(__file__).resolve().parents[2] / "config"
K = 3.0
K_FAST = 5.0
RADIUS_TOL = 0.01  # relative: the 1% band of docs/reference/summary.md#convergence
RATE_TOL = 0.01
DEADLINES_FLOOR = 0.75


def _fly(name, tmp_path, duration, during=None, time_scale=K):
    path = CONFIG / name
    plan = build_plan(load_scenario(path))
    opts = SwarmOptions(
        scenario_path=path, time_scale=time_scale, duration_s=duration, log_dir=tmp_path, roll_rate_dps=1000
    )
    with Swarm(plan, opts) as swarm:
        pids = swarm.pids()
        if during is not None:
            during(swarm)
        flown = swarm.run_for(duration, ignore=getattr(swarm, "ignored", set()))
    for pid in pids:  # nothing left behind
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    summary, _ = swarm_summary(plan, load_tracks(tmp_path, swarm.ids), "swarm-mock", flown)
    return plan, summary


def _why(summary) -> str:
    """The per-aircraft figures a failed verdict is read from (the summary dict prints cut short)."""
    keys = (
        "id",
        "converged",
        "t_converged",
        "radius_final",
        "radius_expected",
        "turn_rate_final",
        "turn_rate_expected",
    )
    rows = [{k: v.get(k) for k in (*keys, "deadlines_met", "out_neighbour")} for v in summary["vehicles"]]
    return "\n".join(str(r) for r in rows)


def _by_id(summary):
    return {v["id"]: v for v in summary["vehicles"]}


def _inject_garbage(swarm):
    """Garbage, wrong-version, non-finite and spoofed states on the swarm's keys."""
    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", f'["{swarm.bus_endpoint}"]')
    conf.insert_json5("scouting/multicast/enabled", "false")
    while swarm.flown_s() < 5.0:  # after formation: the flood must not change the flight either
        time.sleep(0.02)
    prefix = f"circumnav/{swarm.swarm_name}"
    spoof = msgspec.msgpack.encode(
        [1, 1, "leader", 0.0, 500.0, 500.0, 47.4, 8.5, 500.0, 0.0, 28.0, 0.0, None, 0, 1, 10**9, False, 1]
    )
    genuine = swarm.observer.latest(1).msg  # leader 1's real session (an unsecured bus shows it)
    issue10 = [  # the spoofs of issue 10: a huge seq, a clock jump, an unknown id posing as a leader
        msgspec.structs.replace(genuine, seq=2**63 - 1),
        msgspec.structs.replace(genuine, seq=genuine.seq + 40, time_s=1e6),  # within the free seq gap
        msgspec.structs.replace(genuine, id=9, root_leader=9, x_m=genuine.x_m + 5.0),
    ]
    with zenoh.open(conf) as session:
        for msg in issue10:
            session.put(f"{prefix}/{msg.id}/state", encode(msg))
        for k in range(200):
            session.put(f"{prefix}/2/state", os.urandom(k % 300 + 1))
            session.put(f"{prefix}/3/state", msgspec.msgpack.encode([2, 3, "follower"]))
            session.put(f"{prefix}/4/state", spoof)  # id 1's state under 4's key
            session.put(
                f"{prefix}/1/state", spoof.replace(b"\xcb", b"\xcb", 1)[:-9] + msgspec.msgpack.encode(float("nan"))
            )
            session.put(f"{prefix}/007/state", spoof)


def test_case1_through_the_full_stack_agrees_with_the_batch_simulator(tmp_path):
    # Arrange / Act: garbage and spoofed messages are thrown at the bus while the swarm flies.
    # 150 s: the code before this stop, alone on this machine, was once not converged at 100 s
    # (judged on the last 10 s) with 99.4-99.9% of its ticks run.
    plan, summary = _fly("case1.toml", tmp_path, 150.0, during=_inject_garbage)
    batch, _ = simulate(plan, 150.0, 0.01)
    # Assert: the same graph, the same radii and rates, all converged.
    assert summary["converged"], _why(summary)
    swarm_v, batch_v = _by_id(summary), _by_id(batch)
    for vid, b in batch_v.items():
        s = swarm_v[vid]
        assert (s["out_neighbour"], s["root_leader"]) == (b["out_neighbour"], b["root_leader"])
        assert abs(s["radius_final"] - b["radius_final"]) <= RADIUS_TOL * b["radius_expected"]
        assert abs(s["turn_rate_final"] - b["turn_rate_final"]) <= RATE_TOL * abs(b["turn_rate_expected"])
        # A floor, not a figure: a loop that stalls or spins falls far below it. How many ticks
        # an agent runs depends on the machine (0.9462 in a clean run here in a slow hour, 0.83
        # beside another test session); bench/bench_swarm.py measures it.
        assert s["deadlines_met"] >= DEADLINES_FLOOR
    # Nothing the garbage carried reached a decision: no re-selection was ever logged. An agent
    # that steers on its out-neighbour hears only that aircraft's key (a leader none), so the
    # refusals are counted by those whose out-neighbour's key was attacked: 1 (malformed) and
    # 4 (aircraft 1's state under 4's key: spoofed); they hear it from the start, on the wide
    # subscription while forming or on the narrow one after.
    refused = collections.Counter()
    for vid in swarm_v:
        _, _, events = read_flight_log(latest_log(tmp_path, vid))
        assert not [e for e in events if e["event"].startswith("dropped") and e["t"] < 95.0]
        stopped = [e for e in events if e["event"] == "stopped"][0]
        refused.update(stopped["bus_dropped"])
        if swarm_v[vid]["out_neighbour"] == 1:
            assert stopped["bus_dropped"].get("malformed", 0) > 0, (vid, stopped)
        if swarm_v[vid]["out_neighbour"] == 4:
            assert stopped["bus_dropped"].get("spoofed", 0) > 0, (vid, stopped)
    assert refused["spoofed"] > 0 and refused["malformed"] > 0, refused


def test_case2_converges_with_two_leaders(tmp_path):
    # Six aircraft at 1.4-1.8 rad/s, at 3x like every run here that must converge.
    plan, summary = _fly("case2.toml", tmp_path, 150.0)
    batch, _ = simulate(plan, 150.0, 0.01)
    assert batch["converged"]
    assert summary["converged"], _why(summary)
    for v in summary["vehicles"]:
        assert (v["out_neighbour"], v["root_leader"]) == (
            plan.vehicle(v["id"]).out_neighbour,
            plan.vehicle(v["id"]).root_leader,
        )


def test_unstable_gains_report_not_converged(tmp_path):
    _, summary = _fly("case1_unstable.toml", tmp_path, 60.0, time_scale=K_FAST)
    assert summary["converged"] is False
    assert not all(v["converged"] for v in summary["vehicles"] if v["role"] == "follower")


def test_killing_an_agent_makes_its_in_neighbours_reselect(tmp_path):
    # Case 1: 2 follows 4. Kill agent 4 early; 2 must drop it within a couple of seconds and re-join.
    def kill_four(swarm):
        while swarm.flown_s() < 10.0:
            time.sleep(0.02)
        os.kill(swarm.agents[4].pid, signal.SIGKILL)
        swarm.agents[4].proc.wait(5)
        swarm.ignored = {4}

    # 150 s: after the re-selection at ~12 s aircraft 2 settled at 92.5 s in one run here (on a
    # machine shared with another test session), and 110 s judged it on its last 11 s.
    _, summary = _fly("case1.toml", tmp_path, 150.0, during=kill_four)
    _, ticks, events = read_flight_log(latest_log(tmp_path, 2))
    dropped = [e for e in events if e["event"].startswith("dropped out-neighbour 4")]
    # Liveliness loss or the 1.5 s stale timeout, whichever the agent notices first.
    assert dropped and ("left the bus" in dropped[0]["event"] or "stale" in dropped[0]["event"])
    chosen = [e for e in events if e["event"].startswith("out-neighbour") and e["t"] > dropped[0]["t"]]
    assert chosen and chosen[0]["t"] - dropped[0]["t"] <= 2.0
    two = _by_id(summary)[2]
    assert two["out_neighbour"] != 4 and two["root_leader"] == 1 and two["converged"], _why(summary)
