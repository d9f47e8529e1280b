"""A dead or frozen agent leaves its aircraft circling the target by the autopilot's own means
(docs/reference/arduplane.md): after entering GUIDED each agent sent a DO_REPOSITION to its
planned orbit about the target, at its own altitude layer, so ArduPlane's 3 s GUIDED timeout
flies that orbit. Judged from the vehicle's own .tlog in a mock swarm (`mission swarm`), with
kill-agent and stop-agent faults; and the strict profile (ArduPlane's parameters only, no CN_*)
flies the built-in swarm to convergence."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pymavlink import mavutil

from mission.agent.safehold import hold_orbit
from mission.link.frames import EnuFrame
from mission.plan import build_plan
from mission.scenario import load_scenario
from tests.processes import run_cli

pytestmark = [pytest.mark.integration, pytest.mark.slow]
CONFIG = Path(__file__).resolve().parents[2] / "config"
SCENARIO = CONFIG / "realistic.toml"
FAULTED = 3  # a follower: 264 m counter-clockwise at 130 m
FAULT_AT_S = 30.0
SETTLE_S = 60.0  # from the fault until judged: back on the orbit (one lap at ~22 m/s is ~75 s)
K = 4


def swarm(tmp_path: Path, duration_s: float | None, *extra: str, scenario: Path | None = SCENARIO, k=K) -> dict:
    """``mission swarm`` (the built-in swarm with ``scenario`` None) and its summary JSON."""
    out = tmp_path / "summary.json"
    cmd = [sys.executable, "-m", "mission.cli", "swarm", *([str(scenario)] if scenario else []), "--time-scale", str(k)]
    cmd += [*(["--duration", str(duration_s)] if duration_s else []), "--log-dir", str(tmp_path / "logs")]
    cmd += ["--json", str(out), *extra]
    done = run_cli(cmd, timeout=600, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    # exit 1: flown, not converged (these short faulted runs end before the followers settle)
    assert done.returncode in (0, 1) and out.exists(), done.stderr.decode()[-2000:]
    return json.loads(out.read_text())


def vehicle_track(
    log_dir: Path, vehicle_id: int, after_s: float, until_s: float = math.inf
) -> tuple[np.ndarray, list[int]]:
    """``(N, 3)`` ENU positions (scenario frame) from the vehicle's own .tlog between ``after_s``
    and ``until_s`` vehicle seconds, and the modes its heartbeats reported in that time."""
    scenario = load_scenario(SCENARIO)
    frame = EnuFrame.from_origin(scenario.world.origin)
    (path,) = sorted(log_dir.glob(f"vehicle-{vehicle_id}-*.tlog"))
    tlog = mavutil.mavlink_connection(str(path))
    points, modes, now_s = [], [], 0.0
    while (msg := tlog.recv_match(type=["GLOBAL_POSITION_INT", "HEARTBEAT"])) is not None:
        if msg.get_srcSystem() != vehicle_id:
            continue
        if msg.get_type() == "GLOBAL_POSITION_INT":
            now_s = msg.time_boot_ms / 1000.0
            if after_s <= now_s < until_s:
                points.append(frame.to_enu(msg.lat * 1e-7, msg.lon * 1e-7, msg.relative_alt * 1e-3 + frame.alt_m))
        elif after_s <= now_s < until_s and msg.autopilot == mavutil.mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA:
            modes.append(msg.custom_mode)
    return np.array(points, dtype=float), modes


def assert_circles_its_orbit(log_dir: Path, vehicle_id: int, after_s: float, until_s: float) -> None:
    orbit = hold_orbit(build_plan(load_scenario(SCENARIO)), vehicle_id)
    track, modes = vehicle_track(log_dir, vehicle_id, after_s, until_s)
    assert len(track) > 100 and set(modes) == {15}, set(modes)  # still GUIDED: no failsafe, no RTL
    east, north = track[:, 0] - orbit.centre_m[0], track[:, 1] - orbit.centre_m[1]
    radius = np.hypot(east, north)
    assert np.median(radius) == pytest.approx(orbit.radius_m, rel=0.05), (np.median(radius), orbit)
    assert np.median(track[:, 2]) == pytest.approx(orbit.altitude_m, abs=3.0)  # its own layer
    swept = np.unwrap(np.arctan2(north, east))
    assert (swept[-1] - swept[0]) * (1 if orbit.ccw else -1) > math.pi / 2  # going round, its way


JUDGED_S = 30.0  # how long it is judged on its orbit
FROZEN_S = SETTLE_S + JUDGED_S  # stop-agent: frozen through the judged window, then resumed


@pytest.mark.parametrize("action", ["kill-agent", "stop-agent"])
def test_a_dead_or_frozen_agents_aircraft_keeps_circling_the_target(tmp_path, action):
    fault = f"{FAULT_AT_S:g}:{action}:{FAULTED}" + (f":{FROZEN_S:g}" if action == "stop-agent" else "")
    summary = swarm(tmp_path, FAULT_AT_S + FROZEN_S + 10.0, "--fault", fault)
    f = summary["faults"][0]
    assert f["loiter_after_s"] is not None and 2.8 <= f["loiter_after_s"] <= 3.6, f  # ArduPlane's 3 s
    judged_from = FAULT_AT_S + SETTLE_S
    assert_circles_its_orbit(tmp_path / "logs", FAULTED, judged_from, judged_from + JUDGED_S)
    log = "".join(p.read_text() for p in sorted((tmp_path / "logs").glob(f"agent-{FAULTED}-*.jsonl")))
    assert "GUIDED target (the autopilot's hold if the agent stops): 264 m counter-clockwise" in log


def parameter_names(log_dir: Path, vehicle_id: int) -> set[str]:
    """The parameters the vehicle told its agent about (PARAM_VALUE in its own .tlog)."""
    (path,) = sorted(log_dir.glob(f"vehicle-{vehicle_id}-*.tlog"))
    tlog = mavutil.mavlink_connection(str(path))
    names = set()
    while (msg := tlog.recv_match(type="PARAM_VALUE")) is not None:
        names.add(msg.param_id)
    return names


def test_the_strict_profile_flies_the_built_in_swarm(tmp_path):
    """`mission swarm` (the built-in swarm: five aircraft, one with a damaged aileron, 600 s) with
    vehicles that have ArduPlane's parameters only."""
    summary = swarm(
        tmp_path, None, "--vehicle-profile", "strict", scenario=None, k=3
    )  # 5x left follower 4 short of its band on a loaded 2-core machine
    assert summary["converged"], {v["id"]: (v["radius_final"], v["radius_expected"]) for v in summary["vehicles"]}
    logs = tmp_path / "logs"
    ids = [v["id"] for v in summary["vehicles"]]
    assert len(ids) == 5
    for vehicle_id in ids:
        names = parameter_names(logs, vehicle_id)
        assert "ROLL_LIMIT_DEG" in names and not any(n.startswith("CN_") for n in names), names
    texts = "".join(p.read_text() for p in logs.glob("agent-*.jsonl"))
    assert "does not report CN_STEER_OWNER" in texts  # no extension: it flew anyway
    assert texts.count("GUIDED target (the autopilot's hold") == len(ids)
