"""`mission vehicle` as a process under hostile input: it never exits, takes its [safety] table,
signs with a passphrase file and keeps a numbered .tlog of its own."""

import math

import pytest
from pymavlink import mavutil

from tests.link.raw_station import RawStation
from vehicles.mavlink_profile import MAV_CMD_GUIDED_CHANGE_SPEED
from vehicles.mavlink_profile import mavlink as M
from vehicles.signing import key_from_passphrase

from .vehicle_process import vehicle_process

pytestmark = pytest.mark.integration
NAN = math.nan


def test_nan_commands_are_denied_and_the_process_keeps_running():
    with vehicle_process("--time-scale", "4") as (proc, port, line):
        s = RawStation(port, component_id=190)
        s.hello()
        for command, params in [
            (M.MAV_CMD_DO_SET_MODE, (NAN, NAN)),
            (M.MAV_CMD_SET_MESSAGE_INTERVAL, (NAN, math.inf)),
            (M.MAV_CMD_REQUEST_MESSAGE, (math.inf,)),
            (M.MAV_CMD_DO_CHANGE_SPEED, (NAN, NAN)),
            (MAV_CMD_GUIDED_CHANGE_SPEED, (NAN, NAN)),
        ]:
            assert s.command(command, *params, target=2) == M.MAV_RESULT_DENIED
        s.send(M.MAVLink_param_set_message(2, 1, b"CN_ROLL_LFT_DEG", NAN, M.MAV_PARAM_TYPE_REAL32))
        value = s.wait_for(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == "CN_ROLL_LFT_DEG")
        assert math.isfinite(value.param_value)
        s.wait_for(lambda m: m.get_type() == "HEARTBEAT")
        assert proc.poll() is None
        s.close()


def test_the_safety_table_becomes_the_fence_and_failsafe_parameters():
    with vehicle_process("--time-scale", "2", scenario="jsbsim_pair.toml", vehicle_id=1) as (proc, port, line):
        assert "fence on" in line
        s = RawStation(port)
        s.hello()
        want = {
            "FENCE_ENABLE": 1,
            "FENCE_TYPE": 11,
            "FENCE_RADIUS": 1500,
            "FENCE_ALT_MIN": 30,
            "FENCE_ALT_MAX": 400,
            "FENCE_ACTION": 1,
            "FS_LONG_TIMEOUT": 20,
            "FS_LONG_ACTN": 1,
        }
        for name, value in want.items():
            s.send(M.MAVLink_param_request_read_message(1, 1, name.encode(), -1))
            got = s.wait_for(lambda m, n=name: m.get_type() == "PARAM_VALUE" and m.param_id == n)
            assert got.param_value == pytest.approx(value), name
        status = s.wait_for(lambda m: m.get_type() == "SYS_STATUS")
        assert status.onboard_control_sensors_health & M.MAV_SYS_STATUS_GEOFENCE  # on, not breached
        s.close()


def test_signing_key_file_and_a_numbered_tlog_per_start(tmp_path):
    key_file = tmp_path / "passphrase"
    key_file.write_text("a passphrase\n")
    logs = tmp_path / "tlogs"
    for run in (1, 2):
        args = ("--signing-key", str(key_file), "--tlog-dir", str(logs))
        with vehicle_process(*args) as (proc, port, line):
            assert "signed" in line and f"vehicle-2-{run}.tlog" in line
            s = RawStation(port, key=key_from_passphrase("a passphrase"))
            s.hello()
            assert s.command(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 12, target=2) == 0
            s.close()
    files = sorted(p.name for p in logs.iterdir())
    assert files == ["vehicle-2-1.tlog", "vehicle-2-2.tlog"]
    log = mavutil.mavlink_connection(str(logs / files[0]))
    seen = set()
    while (msg := log.recv_match()) is not None:
        seen.add((msg.get_srcSystem(), msg.get_type()))
    assert {(2, "HEARTBEAT"), (250, "HEARTBEAT"), (250, "COMMAND_LONG"), (2, "COMMAND_ACK")} <= seen


def test_a_missing_signing_key_file_is_one_clear_line(tmp_path):
    import subprocess
    import sys

    from tests.conftest import CONFIG, ROOT

    cmd = [sys.executable, "-m", "mission.cli.vehicle", "--scenario", str(CONFIG / "case1.toml"), "--id", "2"]
    result = subprocess.run(
        cmd + ["--signing-key", str(tmp_path / "nope")], cwd=ROOT, capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 2 and result.stderr.strip().count("\n") == 0
    assert "signing key file" in result.stderr
