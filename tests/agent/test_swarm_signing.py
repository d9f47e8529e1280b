"""`mission swarm` signs by default (a fresh passphrase per run, every vehicle and agent) and flies
unsigned with --no-signing, saying which. Real processes on 127.0.0.1."""

from __future__ import annotations

import json
import sys

import pytest
from pymavlink import mavutil

from mission.plan import build_plan
from mission.scenario import load_scenario
from mission.swarm.run import Swarm, SwarmOptions
from tests.conftest import CONFIG, ROOT
from tests.processes import run_cli
from vehicles.mavlink_profile import COMPANION_COMPONENT

pytestmark = [pytest.mark.integration, pytest.mark.slow]
PAIR = CONFIG / "jsbsim_pair.toml"  # three aircraft that start on their orbits; mock vehicles here
SIGNED = 0x01  # MAVLink 2 incompat flag


def sent_frames(tlog):
    """Signed flags of the frames an agent sent, from its .tlog."""
    log = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    flags = []
    while (msg := log.recv_match()) is not None:
        if msg.get_type() != "BAD_DATA" and msg.get_srcComponent() == COMPANION_COMPONENT:
            flags.append(bool(msg.get_header().incompat_flags & SIGNED))
    return flags


def test_default_swarm_is_signed_end_to_end_and_flies(tmp_path):
    plan = build_plan(load_scenario(PAIR))
    opts = SwarmOptions(scenario_path=PAIR, time_scale=10.0, duration_s=15.0, log_dir=tmp_path)
    with Swarm(plan, opts) as swarm:
        flown = swarm.run_for(15.0)
        firsts = [c.first_line for c in swarm.vehicle_processes()]
        key_file = swarm.signing_key_file
    assert flown >= 15.0
    assert key_file == tmp_path / "signing.key" and len(key_file.read_text().strip()) >= 32
    assert key_file.stat().st_mode & 0o077 == 0  # owner-only
    assert all("signed" in line for line in firsts), firsts
    for i in swarm.ids:
        flags = sent_frames(tmp_path / f"agent-{i}-1.tlog")
        # Setpoints, commands, parameter reads, heartbeats: all of them (how many depends on how
        # many ticks a loaded machine lets through, not on signing).
        assert len(flags) > 20 and all(flags), (i, len(flags), flags.count(False))


def test_no_signing_flies_unsigned_and_says_so(tmp_path):
    run = run_cli(
        [sys.executable, "-m", "mission.cli", "swarm", str(PAIR), "--time-scale", "10", "--duration", "10",
         "--no-signing", "--log-dir", str(tmp_path / "logs")],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert run.returncode in (0, 1), run.stderr
    summary = json.loads(run.stdout)
    # A 10 s flight need not converge: the exit code says whether it did (0) or not (1).
    assert run.returncode == (0 if summary["converged"] else 1), run.stderr
    assert "MAVLink signing OFF (--no-signing)" in run.stderr
    assert len(summary["vehicles"]) == 3
    assert not (tmp_path / "logs" / "signing.key").exists()
    flags = sent_frames(tmp_path / "logs" / "agent-1-1.tlog")
    assert len(flags) > 20 and not any(flags)
