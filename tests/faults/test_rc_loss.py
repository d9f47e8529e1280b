"""The rc-loss fault (`--fault T:rc-loss:ID:DUR`) in a mixed mock swarm, and each autopilot's
reaction as its own .tlog shows it (docs/guides/hosts-and-faults.md#faults):

- PX4 (NAV_RCL_ACT 2, the default): RC lost after COM_RC_LOSS_T (0.5 s), Hold for COM_FAIL_ACT_T
  (5 s), then Return; the Return stays after the RC comes back (docs/reference/px4.md);
- ArduPlane in GUIDED (THR_FAILSAFE 1, FS_SHORT_ACTN 0: the short failsafe keeps GUIDED), then
  after FS_LONG_TIMEOUT (the scenario's 20 s) FS_LONG_ACTN 1 (the scenario's "rtl"): RTL
  (docs/reference/arduplane.md)."""

from pathlib import Path

import pytest
from pymavlink import mavutil

from vehicles.px4 import facts

from .test_autopilot_hold import swarm

pytestmark = [pytest.mark.integration, pytest.mark.slow]
SCENARIO = Path(__file__).resolve().parents[2] / "config" / "mixed_px4.toml"
PX4_ID, ARDUPLANE_ID = 2, 4
AT_S, FOR_S = 20.0, 40.0
GUIDED, RTL = 15, 11


def modes_after(log_dir: Path, vehicle_id: int, after_s: float) -> tuple[list[tuple[float, int]], list[str]]:
    """``[(t, custom_mode)]`` of the vehicle's own heartbeats from ``after_s`` on, each mode once
    as it changes, and its STATUSTEXTs then."""
    (path,) = sorted(log_dir.glob(f"vehicle-{vehicle_id}-*.tlog"))
    tlog = mavutil.mavlink_connection(str(path))
    changes: list[tuple[float, int]] = []
    texts, now_s = [], 0.0
    while (msg := tlog.recv_match(type=["GLOBAL_POSITION_INT", "HEARTBEAT", "STATUSTEXT"])) is not None:
        if msg.get_srcSystem() != vehicle_id:
            continue
        kind = msg.get_type()
        if kind == "GLOBAL_POSITION_INT":
            now_s = msg.time_boot_ms / 1000.0
        elif now_s < after_s:
            continue
        elif kind == "STATUSTEXT":
            texts.append(msg.text)
        elif msg.type == mavutil.mavlink.MAV_TYPE_FIXED_WING and (not changes or changes[-1][1] != msg.custom_mode):
            changes.append((now_s, msg.custom_mode))
    return changes, texts


def test_rc_loss_px4_holds_then_returns_arduplane_goes_rtl_after_fs_long_timeout(tmp_path):
    faults = [
        "--fault",
        f"{AT_S:g}:rc-loss:{PX4_ID}:{FOR_S:g}",
        "--fault",
        f"{AT_S:g}:rc-loss:{ARDUPLANE_ID}:{FOR_S:g}",
    ]
    # 3x, not 4x: COM_OF_LOSS_T (1 s) is a third of a second of wall time then, room for a loaded machine
    summary = swarm(tmp_path, AT_S + FOR_S + 30.0, *faults, scenario=SCENARIO, k=3)
    assert {f["action"] for f in summary["faults"]} == {"rc-loss"}
    # Judged from when each was carried out, on its own clock: a starved orchestrator can be late.
    lost_at = {f["id"]: f["injected_at"] for f in summary["faults"]}
    assert all(f.get("ended_at") is not None for f in summary["faults"]), summary["faults"]
    logs = tmp_path / "logs"

    px4, texts = modes_after(logs, PX4_ID, AT_S - 1.0)
    names = [facts.MODE_NAMES.get(m, m) for _, m in px4]
    assert names[:3] == ["OFFBOARD", "AUTO.LOITER", "AUTO.RTL"], (names, texts)
    (hold_at, _), (rtl_at, _) = px4[1], px4[2]
    t0 = lost_at[PX4_ID]
    assert t0 < hold_at < t0 + 2.0 and rtl_at - hold_at == pytest.approx(5.0, abs=1.0), (t0, px4)
    assert names[-1] == "AUTO.RTL"  # kept after the RC came back at AT_S + FOR_S
    assert "Manual control lost" in texts and "Manual control regained" in texts, texts

    plane, texts = modes_after(logs, ARDUPLANE_ID, AT_S - 1.0)
    assert [m for _, m in plane][:2] == [GUIDED, RTL], (plane, texts)
    t0 = lost_at[ARDUPLANE_ID]
    assert plane[1][0] - t0 == pytest.approx(20.0 + 1.5, abs=2.0), (t0, plane)  # FS_SHORT_TIMEOUT, then 20 s
    assert any("Failsafe On" in t for t in texts), texts
