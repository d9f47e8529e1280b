"""`mission start --vehicle DEVICE,BAUD` as a process: preflight GO over the serial link, the link
budget printed, then GUIDED and armed, on a signed vehicle behind a paced pty relay."""

import select
import signal
import subprocess
import sys
import time

import pytest

import mission.scenario
from mission.cli.vehicle import safety_params
from mission.scenario import load_scenario
from tests.bus.helpers import start_router, stop
from tests.conftest import ROOT
from vehicles.endpoint import VehicleEndpoint
from vehicles.mavlink_io import signing_key
from vehicles.registry import make_backend
from vehicles.scenario_init import initial_state

pytestmark = pytest.mark.integration
BUILTIN = mission.scenario.__file__.replace("__init__.py", "builtin.toml")
SCENARIO = load_scenario(BUILTIN)
ID = 3
PASSPHRASE = "serial start passphrase"


def test_mission_start_flies_a_signed_vehicle_over_serial(relay_factory, tmp_path):
    relay = relay_factory(57600)
    key_file = tmp_path / "signing.key"
    key_file.write_text(PASSPHRASE)
    origin = SCENARIO.world.origin
    vehicle = VehicleEndpoint(
        make_backend("mock", initial_state(SCENARIO, ID)),
        system_id=ID,
        urls=[relay.url("vehicle")],
        home=(origin.lat_deg, origin.lon_deg, origin.alt_m),
        signing_key=signing_key(PASSPHRASE),
        initial_params=safety_params(SCENARIO, ID),
    ).start()
    router = start_router()
    cmd = [sys.executable, "-m", "mission.cli.start", "--scenario", BUILTIN, "--id", str(ID)]
    cmd += ["--vehicle", relay.url("agent", form="comma"), "--signing-key", str(key_file)]
    cmd += ["--bus", router.endpoint, "--insecure", "--log-dir", str(tmp_path / "logs")]
    agent = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lines = _read_until(agent, "flying", timeout_s=90.0)
        assert len(lines) == 1  # stdout's first line is the "flying" one; preflight and budget go to stderr
        deadline = time.monotonic() + 10.0
        while not (vehicle.armed and vehicle.mode_name == "GUIDED") and time.monotonic() < deadline:
            time.sleep(0.05)
        assert vehicle.armed and vehicle.mode_name == "GUIDED"
        assert vehicle.stats()["unsigned_rejected"] >= 1  # preflight's unsigned probe, ignored

        # unplug the agent's end for longer than the 3 s heartbeat timeout, then plug it back
        relay.unplug("agent")
        lost_at = time.monotonic()
        while not vehicle.loitering and time.monotonic() - lost_at < 15.0:
            time.sleep(0.05)
        assert vehicle.loitering  # no setpoints for 3 s: the vehicle flies its own loiter
        while time.monotonic() - lost_at < 4.0:  # a condition of the test (beyond the timeout), not a wait
            time.sleep(0.1)
        assert agent.poll() is None, "the agent gave up on its unplugged vehicle"
        applied = vehicle.stats()["setpoints_applied"]
        relay.replug("agent")
        back = time.monotonic()
        while (vehicle.loitering or vehicle.stats()["setpoints_applied"] == applied) and time.monotonic() < back + 10:
            time.sleep(0.02)
        resumed_s = time.monotonic() - back
        print(f"\nmission start over serial: steering again {resumed_s:.2f} s after the device came back")
        assert not vehicle.loitering and vehicle.stats()["setpoints_applied"] > applied  # steering again
        assert resumed_s < 2.0
        assert agent.poll() is None
    finally:
        if agent.poll() is None:
            agent.send_signal(signal.SIGTERM)
        try:
            agent.wait(timeout=20)
        except subprocess.TimeoutExpired:
            agent.kill()
            agent.wait(timeout=5)
        vehicle.stop()
        stop(router.proc)
    err = agent.stderr.read()
    assert agent.returncode == 0, err
    assert f"preflight: GO for aircraft {ID}" in err, err
    assert "link budget:" in err and "of 5760 B/s" in err, err
    assert "serial device lost" in err and "serial device back" in err, err


def _read_until(proc, marker: str, timeout_s: float) -> list[str]:
    """stdout lines up to and including the first containing ``marker``."""
    lines: list[str] = []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise AssertionError(f"agent exited {proc.returncode}: {lines} {proc.stderr.read()}")
        ready, _, _ = select.select([proc.stdout], [], [], 0.2)
        if ready:
            line = proc.stdout.readline()
            lines.append(line.rstrip())
            if marker in line:
                return lines
    raise AssertionError(f"no {marker!r} line within {timeout_s:g} s: {lines}")
