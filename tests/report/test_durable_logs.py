"""Real processes: kill -9 an agent mid-flight, restart it, and report on the logs.

Readiness from the processes' own announcements and liveliness; no guessed sleeps.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import zenoh

from mission.agent.flightlog import flight_logs, read_log
from mission.bus import BusConfig, KeySpace, decode
from mission.bus.config import session_config
from mission.plan import build_plan
from mission.report import report, summarise, write_run_record
from mission.scenario import load_scenario
from mission.swarm.procs import spawn
from mission.swarm.run import STARTUP_TIMEOUT_S, Swarm, SwarmOptions, stale_timeout
from tests.processes import run_cli

pytestmark = [pytest.mark.integration, pytest.mark.slow]
ROOT = Path(__file__).resolve().parents[2]
CASE1 = ROOT / "config" / "case1.toml"
K = 5.0


def _wait(predicate, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, what
        time.sleep(0.02)


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _restart_agent(swarm: Swarm, aircraft_id: int) -> None:
    o = swarm.opts
    args = [
        "--scenario", str(o.scenario_path), "--id", str(aircraft_id), "--vehicle", swarm.vehicle_urls[aircraft_id],
        "--bus", swarm.mesh.routers[aircraft_id].client_endpoint, "--zenoh-config",
        str(swarm.opts.log_dir / "zenoh" / f"agent-{aircraft_id}.json5"),
        "--swarm", swarm.swarm_name, "--log-dir", str(o.log_dir),
        "--formation-timeout", "1", "--stale-timeout", f"{stale_timeout(o):g}", "--skip-preflight",
        *(["--bus-keys", str(keys)] if (keys := swarm._trust_dir(aircraft_id)) else ["--insecure"]),
    ]  # fmt: skip
    if swarm.signing_key_file is not None:  # the vehicle takes signed frames only
        args += ["--signing-key", str(swarm.signing_key_file)]
    swarm.agents[aircraft_id] = spawn(f"agent-{aircraft_id}-restart", "mission.cli.start", args, o.log_dir)


def test_kill_9_keeps_every_tick_and_a_restart_starts_a_new_file(tmp_path):
    plan = build_plan(load_scenario(CASE1))
    period = 1.0 / plan.scenario.guidance.rate_hz
    opts = SwarmOptions(scenario_path=CASE1, time_scale=K, duration_s=30.0, log_dir=tmp_path, roll_rate_dps=1000)
    with Swarm(plan, opts) as swarm:
        conf = session_config(BusConfig(swarm=swarm.swarm_name, connect=(swarm.bus_endpoint,)))
        with zenoh.open(conf) as tap:
            # Every state 3 publishes, kept (a FIFO): the last one is the last tick it ran.
            sub = tap.declare_subscriber(KeySpace(swarm.swarm_name).state(3), zenoh.handlers.FifoChannel(1_000_000))
            _wait(lambda: swarm.flown_s() >= 5.0, 60.0, "the swarm did not fly")
            os.kill(swarm.agents[3].pid, signal.SIGKILL)
            swarm.agents[3].proc.wait(5)
            # Everything 3 published before it died has arrived once its presence is gone (one link).
            _wait(lambda: 3 not in swarm.observer.alive_ids(), 10.0, "agent 3 still present")
            last_published = None
            while (sample := sub.try_recv()) is not None:
                last_published = decode(sample.payload.to_bytes()).time_s
            sub.undeclare()
        old = flight_logs(tmp_path, 3)
        assert [p.name for p in old] == ["agent-3-1.jsonl"]
        digest = _digest(old[0])
        killed = read_log(old[0])
        _restart_agent(swarm, 3)
        _wait(lambda: 3 in swarm.observer.alive_ids(), STARTUP_TIMEOUT_S, "agent 3 did not come back")
        restarted = tmp_path / "agent-3-2.jsonl"
        _wait(lambda: len(read_log(restarted).ticks) >= 20, 60.0, "the restarted agent 3 does not fly")
        flown = swarm.flown_s()
        # The others' logs up to there before the swarm stops (a starved agent runs a few ticks
        # behind its vehicle's clock; stopped then, its log would end before the window does).
        others = [i for i in swarm.ids if i != 3]
        _wait(
            lambda: all(read_log(flight_logs(tmp_path, i)[-1]).ticks[-1]["t"] >= flown - period for i in others),
            30.0,
            "the other agents did not log up to the flown time",
        )
    # The killed agent's log: every tick up to at most one control period before the kill.
    assert last_published is not None
    assert killed.ticks[-1]["t"] >= last_published - period - 1e-9, (killed.ticks[-1]["t"], last_published)
    assert killed.line_gaps == [] and killed.torn <= 1 and not killed.stopped
    # The restart: a new file; the old one byte for byte as it was.
    assert [p.name for p in flight_logs(tmp_path, 3)] == ["agent-3-1.jsonl", "agent-3-2.jsonl"]
    assert _digest(old[0]) == digest
    assert read_log(tmp_path / "agent-3-2.jsonl").header["start"] == 2
    # The report says what is missing: the ticks between the kill and the restart.
    rep = summarise(plan, [tmp_path], swarm.swarm_name, "swarm-mock", flown)
    three = {v["id"]: v for v in rep.summary["vehicles"]}[3]
    assert rep.summary["logs_complete"] is False
    assert three["ticks_missing"] > 0
    assert any("without a stop record" in issue for issue in three["log_issues"])
    others = [v for v in rep.summary["vehicles"] if v["id"] != 3]
    assert all(v["ticks_missing"] == 0 and "log_issues" not in v for v in others), others
    assert rep.summary["min_separation_m"] > 0 and len(rep.summary["min_separation_pair"]) == 2


def test_mission_report_on_a_swarm_log_dir_equals_the_swarm_summary(tmp_path):
    cmd = [sys.executable, "-m", "mission.cli"]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    logs, swarm_json = tmp_path / "logs", tmp_path / "swarm.json"
    flown = run_cli(
        [*cmd, "swarm", str(CASE1), "--time-scale", "5", "--duration", "20", "--roll-rate", "1000",
         "--log-dir", str(logs), "--json", str(swarm_json)],
        capture_output=True, text=True, cwd=ROOT, env=env, timeout=240,
    )  # fmt: skip
    assert flown.returncode in (0, 1), flown.stderr
    converged = json.loads(swarm_json.read_text())["converged"]
    assert flown.returncode == (0 if converged else 1), flown.stderr  # 20 s need not converge
    rep = subprocess.run(
        [*cmd, "report", str(logs), "--json", "-", "--plot", str(tmp_path / "fig")],
        capture_output=True, text=True, cwd=ROOT, env=env, timeout=240,
    )  # fmt: skip
    assert rep.returncode == 0, rep.stderr
    summary = json.loads(swarm_json.read_text())
    assert json.loads(rep.stdout) == summary
    assert summary["logs_complete"] is True and all(v["ticks_missing"] == 0 for v in summary["vehicles"])
    assert list((tmp_path / "fig").glob("*.png"))
    # Without the run record (logs copied from hosts) the scenario still comes from the logs.
    (logs / "swarm.json").unlink()
    bare = report([logs]).summary
    assert bare["backend"] == "logs" and bare["vehicles"][0]["id"] == summary["vehicles"][0]["id"]


def test_report_refuses_what_it_cannot_use(tmp_path):
    cmd = [sys.executable, "-m", "mission.cli", "report"]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    empty = subprocess.run([*cmd, str(tmp_path)], capture_output=True, text=True, cwd=ROOT, env=env, timeout=120)
    assert empty.returncode == 2 and "no flight logs" in empty.stderr and "Traceback" not in empty.stderr
    missing = subprocess.run([*cmd, str(tmp_path / "nope")], capture_output=True, text=True, cwd=ROOT, env=env)
    assert missing.returncode == 2 and "no such directory" in missing.stderr
    write_run_record(tmp_path, swarm="x", backend="swarm-mock", duration=1.0)  # (a record alone is not logs)
    assert (tmp_path / "swarm.json").is_file()
