"""`mission vehicle` as a process: starts at the scenario state, prints where, stops on signals."""

import math
import signal
import subprocess
import sys

import pytest

from mission.link import MavlinkVehicleLink
from mission.scenario import load_scenario
from tests.conftest import CONFIG, ROOT

from .vehicle_process import vehicle_process

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def case1():
    return load_scenario(CONFIG / "case1.toml")


@pytest.mark.parametrize("stop_signal", [signal.SIGTERM, signal.SIGINT])
def test_vehicle_starts_at_its_scenario_state_and_stops_cleanly(case1, stop_signal):
    spec = case1.vehicle(2)
    with vehicle_process("--time-scale", "2") as (proc, port, line):
        assert "system 2 (mock, case1)" in line and port
        with MavlinkVehicleLink(f"udpout:127.0.0.1:{port}", 2, case1.world.origin) as link:
            link.connect(10.0)
            state = link.wait_state()
        east, north, up = state.position_enu_m
        flown = spec.speed_mps * state.time_s  # straight and level (FBWA) since t = 0
        assert math.hypot(east - spec.position_m[0], north - spec.position_m[1]) == pytest.approx(flown, abs=0.5)
        assert up == pytest.approx(spec.altitude_m, abs=0.1)
        assert state.gamma_rad == pytest.approx(spec.gamma_rad, abs=1e-3)
        proc.send_signal(stop_signal)
        assert proc.wait(timeout=5) == 0
        assert "stopped at t=" in proc.stderr.read()


def test_signed_vehicle_process_obeys_only_the_key(case1, tmp_path):
    key_file = tmp_path / "passphrase"
    key_file.write_text("swarm secret\n")
    with vehicle_process("--signing-key", str(key_file), "--time-scale", "4") as (proc, port, line):
        assert "signed" in line
        from vehicles.signing import key_from_passphrase

        with MavlinkVehicleLink(
            f"udpout:127.0.0.1:{port}", 2, case1.world.origin, signing_key=key_from_passphrase("swarm secret")
        ) as link:
            link.connect(10.0)
            link.prepare_guided(case1.vehicle(2).speed_mps, 100.0)
            assert link.wait_state(newer_than_s=link.wait_state().time_s).mode == "GUIDED"


def test_user_mistakes_are_one_line_and_exit_2():
    cmd = [
        sys.executable,
        "-c",
        "import sys; from mission.cli import main; sys.exit(main(sys.argv[1:]))",
        "vehicle",
        "--scenario",
        str(CONFIG / "case1.toml"),
        "--id",
        "42",
    ]
    result = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=30)
    assert result.returncode == 2
    assert result.stderr.strip().count("\n") == 0 and "no vehicle with id 42" in result.stderr
    result = subprocess.run(
        cmd[:-1] + ["2", "--mavlink", "udpin:127.0.0.1:notaport"], cwd=ROOT, capture_output=True, text=True, timeout=30
    )
    assert result.returncode == 2 and "port 'notaport'" in result.stderr


def test_the_strict_profile_has_arduplanes_parameters_only():
    from tests.link.raw_station import RawStation
    from vehicles.mavlink_profile import mavlink as M

    with vehicle_process("--profile", "strict", scenario="realistic.toml", vehicle_id=1) as (_proc, port, line):
        assert "strict profile" in line
        station = RawStation(port)
        try:
            station.hello()
            station.send(M.MAVLink_param_request_list_message(1, 1))
            first = station.wait_for(lambda m: m.get_type() == "PARAM_VALUE")
            names = {first.param_id}
            while len(names) < first.param_count:
                names.add(station.wait_for(lambda m: m.get_type() == "PARAM_VALUE").param_id)
        finally:
            station.close()
    assert "ROLL_LIMIT_DEG" in names and "FS_GCS_ENABL" in names
    assert not [n for n in names if n.startswith("CN_")], names
