"""A mixed fleet through the full stack (`mission swarm config/mixed_px4.toml`: aircraft 2 and 3
on PX4, the others ArduPlane; docs/reference/px4.md): it converges, the PX4s fly OFFBOARD, and a
PX4 whose agent is killed falls back to its COM_OBL_RC_ACT mode (the scenario's fs_long_action
"rtl": 3, Return) after COM_OF_LOSS_T. Judged from the summary and the vehicles' own .tlogs."""

from pathlib import Path

import pytest
from pymavlink import mavutil

from tests.faults.test_autopilot_hold import swarm
from vehicles.px4 import facts

pytestmark = [pytest.mark.integration, pytest.mark.slow]
SCENARIO = Path(__file__).resolve().parents[2] / "config" / "mixed_px4.toml"
PX4_IDS = (2, 3)
KILLED, KILL_AT_S = 2, 40.0


def heartbeats(log_dir: Path, vehicle_id: int) -> list[tuple[float, int, int]]:
    """``(vehicle time s, autopilot, custom_mode)`` of each heartbeat in the vehicle's own .tlog."""
    (path,) = sorted(log_dir.glob(f"vehicle-{vehicle_id}-*.tlog"))
    tlog = mavutil.mavlink_connection(str(path))
    out, now_s = [], 0.0
    while (msg := tlog.recv_match(type=["GLOBAL_POSITION_INT", "HEARTBEAT"])) is not None:
        if msg.get_srcSystem() != vehicle_id:
            continue
        if msg.get_type() == "GLOBAL_POSITION_INT":
            now_s = msg.time_boot_ms / 1000.0
        elif msg.get_srcComponent() == 1:
            out.append((now_s, msg.autopilot, msg.custom_mode))
    return out


def test_a_mixed_px4_and_arduplane_swarm_converges(tmp_path):
    summary = swarm(tmp_path, None, scenario=SCENARIO, k=4)
    why = {v["id"]: (v["radius_final"], v["radius_expected"], v["deadlines_met"]) for v in summary["vehicles"]}
    assert summary["converged"], why
    assert {v["id"]: v["autopilot"] for v in summary["vehicles"]} == {
        1: "arduplane",
        2: "px4",
        3: "px4",
        4: "arduplane",
        5: "arduplane",
    }
    assert {v["id"]: v["mode"] for v in summary["vehicles"]}[2] == "OFFBOARD"
    for vehicle_id in PX4_IDS:
        beats = heartbeats(tmp_path / "logs", vehicle_id)
        assert {a for _, a, _ in beats} == {mavutil.mavlink.MAV_AUTOPILOT_PX4}
        offboard = [t for t, _, mode in beats if mode == facts.OFFBOARD]
        # OFFBOARD until the swarm stopped its agents; after that PX4's own fallback (Return) flies
        assert offboard and offboard[-1] > beats[-1][0] - 5.0, (offboard[-1:], beats[-1])
        assert {mode for t, _, mode in beats if t > offboard[-1]} <= {facts.MODES["AUTO.RTL"]}
    ardu = heartbeats(tmp_path / "logs", 1)
    assert {a for _, a, _ in ardu} == {mavutil.mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA} and ardu[-1][2] == 15


def test_a_px4_whose_agent_is_killed_falls_back_to_its_com_obl_rc_act_mode(tmp_path):
    swarm(tmp_path, KILL_AT_S + 30.0, "--fault", f"{KILL_AT_S:g}:kill-agent:{KILLED}", scenario=SCENARIO, k=4)
    beats = heartbeats(tmp_path / "logs", KILLED)
    offboard = [t for t, _, mode in beats if mode == facts.OFFBOARD]
    returned = [t for t, _, mode in beats if mode == facts.MODES["AUTO.RTL"]]
    assert offboard and returned, {mode for _, _, mode in beats}
    assert KILL_AT_S - 2.0 <= max(offboard) < min(returned) <= KILL_AT_S + 1.0 + 2.0  # COM_OF_LOSS_T 1 s
    assert all(mode == facts.MODES["AUTO.RTL"] for t, _, mode in beats if t > min(returned))
