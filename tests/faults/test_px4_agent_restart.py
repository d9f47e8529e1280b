"""A PX4 whose agent is killed flies its COM_OBL_RC_ACT mode; the agent started again (the
``restart-agent`` fault) runs the start sequence a fresh start runs (setpoints for 1 s, OFFBOARD,
confirmed by heartbeat) and steers again: the vehicle is in OFFBOARD to the end, which it could
not be without setpoints (COM_OF_LOSS_T). Mock mixed swarm, judged from the vehicle's own .tlog
(docs/reference/px4.md#how-the-agent-flies-px4)."""

import json
from pathlib import Path

import pytest

from vehicles.px4 import facts

from .test_autopilot_hold import swarm
from .test_rc_loss import modes_after

pytestmark = [pytest.mark.integration, pytest.mark.slow]
SCENARIO = Path(__file__).resolve().parents[2] / "config" / "mixed_px4.toml"
PX4_ID = 2
AT_S, DOWN_S, AFTER_S = 20.0, 15.0, 120.0  # a restart takes ~20 s wall on a loaded machine: 80 s at 4x


def test_a_restarted_agent_takes_its_px4_back_into_offboard_and_steers(tmp_path):
    summary = swarm(tmp_path, AT_S + DOWN_S + AFTER_S, "--fault", f"{AT_S:g}:restart-agent:{PX4_ID}:{DOWN_S:g}",
                    scenario=SCENARIO, k=3)  # fmt: skip
    assert [f["action"] for f in summary["faults"]] == ["restart-agent"]
    logs = tmp_path / "logs"
    changes, texts = modes_after(logs, PX4_ID, AT_S - 1.0)
    names = [facts.MODE_NAMES.get(m, m) for _, m in changes]
    # mixed_px4.toml: fs_long_action "rtl" -> COM_OBL_RC_ACT 3, Return at its own layer
    assert names[:3] == ["OFFBOARD", "AUTO.RTL", "OFFBOARD"], (changes, texts)
    back_at = changes[2][0]
    assert AT_S + DOWN_S < back_at, changes
    flights = sorted(logs.glob(f"agent-{PX4_ID}-*.jsonl"))
    assert len(flights) == 2, flights  # the first agent's log and the restarted one's
    second = [json.loads(line) for line in flights[-1].read_text().splitlines()]
    events = {e["event"]: e["t"] for e in second if "event" in e}
    assert "formation exchange skipped: the vehicle is already armed" in events
    ticks = [r for r in second if "bank" in r]
    assert len(ticks) >= 200, len(ticks)  # >= 10 s of its steering at 20 Hz
    # Steered in OFFBOARD until the flight ended: a later change only when its setpoints stopped
    # at the end (COM_OF_LOSS_T after "stopped"), none while it flew.
    later = changes[3:]
    assert not later or later[0][0] >= events["stopped"], (changes, events.get("stopped"))
