"""A PX4 follower cut off from the swarm for longer than its hold timeout: the agent hands it
over into Hold by its own DO_REPOSITION (no override, no COM_OBL_RC_ACT fallback), and when the
partition heals it takes OFFBOARD back and steers (docs/reference/px4.md#how-the-agent-flies-px4).
Mock mixed swarm on emulated hosts, judged from the agent's log and the vehicle's .tlog."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.processes import run_cli
from vehicles.px4 import facts

from .test_rc_loss import modes_after

pytestmark = [pytest.mark.integration, pytest.mark.slow]
SCENARIO = Path(__file__).resolve().parents[2] / "config" / "mixed_px4.toml"
PX4_ID = 2
AT_S, CUT_S = 10.0, 60.0


def test_a_long_partition_hands_a_px4_over_into_hold_and_takes_it_back(tmp_path):
    out = tmp_path / "summary.json"
    cmd = [sys.executable, "-m", "mission.cli", "swarm", str(SCENARIO), "--hosts", "--time-scale", "3"]
    cmd += ["--duration", str(AT_S + CUT_S + 40.0), "--log-dir", str(tmp_path / "logs"), "--json", str(out)]
    cmd += ["--fault", f"{AT_S:g}:partition:{PX4_ID}:{CUT_S:g}"]
    done = run_cli(cmd, timeout=600, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    assert done.returncode in (0, 1) and out.exists(), done.stderr.decode()[-2000:]
    logs = tmp_path / "logs"
    log = "".join(p.read_text() for p in sorted(logs.glob(f"agent-{PX4_ID}-*.jsonl")))
    events = [json.loads(line)["event"] for line in log.splitlines() if '"event"' in line]
    order = [
        next((k for k, e in enumerate(events) if e.startswith(prefix)), None)
        for prefix in (
            "safe hold: orbiting in place",
            "safe hold: no valid out-neighbour for 30 s; handing over",
            "safe hold: handed over, AUTO.LOITER about (0, 0)",
            "safe hold ended after",
            "safe hold ended: the agent's own AUTO.LOITER taken back, steering again",
        )
    ]
    assert None not in order and order == sorted(order), events
    assert not any(e.startswith("pilot override") for e in events), events
    changes, texts = modes_after(logs, PX4_ID, AT_S)
    names = [facts.MODE_NAMES.get(m, m) for _, m in changes]
    assert names[:3] == ["OFFBOARD", "AUTO.LOITER", "OFFBOARD"], (changes, texts)
    hold_at, back_at = changes[1][0], changes[2][0]
    assert AT_S + 30.0 <= hold_at < AT_S + 33.0 and back_at > AT_S + CUT_S, changes
