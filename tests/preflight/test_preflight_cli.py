"""`mission preflight` (and `mission start`'s use of it) as processes against our vehicle and a router.

The vehicle is the real endpoint (mock physics) built from the built-in scenario's aircraft 3
(35 deg left, 12 deg right, [safety] with a fence); each no-go is provoked on the real thing:
a wrong id, a tightened roll limit, a scenario speed outside AIRSPEED_MIN..MAX, no fence, no
signing. Reads go over UDP, and over a paced serial pty for one case.
"""

import contextlib
import io
import json
import re
import subprocess
import sys
from dataclasses import dataclass

import pytest

import mission.scenario
from mission.cli import main
from mission.cli.vehicle import safety_params
from mission.link import MavlinkVehicleLink
from mission.link.frames import EnuFrame
from mission.scenario import load_scenario
from tests.conftest import ROOT
from tests.serial.relay import PtyRelay
from vehicles.endpoint import VehicleEndpoint
from vehicles.mavlink_io import signing_key
from vehicles.registry import make_backend
from vehicles.scenario_init import initial_state

pytestmark = pytest.mark.integration
BUILTIN = mission.scenario.__file__.replace("__init__.py", "builtin.toml")
SCENARIO = load_scenario(BUILTIN)
ID = 3
PASSPHRASE = "preflight test passphrase"
SAFETY_PARAMS = ("FENCE_ENABLE", "FENCE_TYPE", "FENCE_RADIUS", "FS_LONG_ACTN", "FS_LONG_TIMEOUT")


@pytest.fixture
def key_file(tmp_path):
    path = tmp_path / "signing.key"
    path.write_text(PASSPHRASE + "\n")
    return path


def vehicle(system_id=ID, signed=True, urls=("udpin:127.0.0.1:0",)) -> VehicleEndpoint:
    origin = SCENARIO.world.origin
    return VehicleEndpoint(
        make_backend("mock", initial_state(SCENARIO, ID)),
        system_id=system_id,
        urls=list(urls),
        home=(origin.lat_deg, origin.lon_deg, origin.alt_m),
        signing_key=signing_key(PASSPHRASE) if signed else None,
        initial_params=safety_params(SCENARIO, system_id),  # [safety] -> FENCE_*, FS_LONG_*, as `mission vehicle`
    ).start()


def url_of(endpoint) -> str:
    return "udpout:127.0.0.1:" + endpoint.addresses[0].rsplit(":", 1)[1]


def set_params(endpoint, **values) -> None:
    """PARAM_SET over a signed link (as an operator's ground station would); returns once each is read back."""
    origin = EnuFrame(47.397742, 8.545594, 488.0)
    key = signing_key(PASSPHRASE) if endpoint.signing_key else None
    link = MavlinkVehicleLink(url_of(endpoint), endpoint.system_id, origin, signing_key=key)
    try:
        link.connect(5.0)
        for name, value in values.items():
            assert link.set_param(name, value) == pytest.approx(value), name
    finally:
        link.close()


@dataclass
class Run:
    returncode: int
    stdout: str


def preflight(*args, scenario=BUILTIN, vehicle_id=ID, process=False):
    """`mission preflight ARGS`: in this process (the same `mission.cli.main` the console script
    runs; saves an interpreter start per case on a loaded machine) or as a process."""
    argv = ["preflight", "--scenario", str(scenario), "--id", str(vehicle_id), *args]
    if process:
        cmd = [sys.executable, "-m", "mission.cli.preflight", *argv[1:]]
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)
    else:
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            code = main(argv)
        proc = Run(code, out.getvalue())
    by_item: dict[str, list[str]] = {}
    for line in proc.stdout.splitlines():
        if re.match(r"^(GO|NO-GO) ", line):
            by_item.setdefault(line[7:21].strip(), []).append(line)
    return proc.returncode, {item: "\n".join(found) for item, found in by_item.items()}, proc


def test_a_set_up_aircraft_passes(router, key_file, tmp_path):
    v = vehicle()
    try:
        out = tmp_path / "preflight.json"
        code, lines, proc = preflight(
            "--vehicle",
            url_of(v),
            "--signing-key",
            str(key_file),
            "--bus",
            router.endpoint,
            "--json",
            str(out),
            process=True,
        )
        report = json.loads(out.read_text())
        assert report["id"] == ID and len(report["checks"]) >= 12
        assert code == 0, proc.stdout
        assert report["go"] is True and all(c["ok"] for c in report["checks"])
        assert proc.stdout.strip().splitlines()[-1].startswith(f"preflight: GO for aircraft {ID}")
    finally:
        v.stop()


def test_wrong_id(router, key_file):
    v = vehicle(system_id=ID)
    try:
        code, lines, _ = preflight(
            "--vehicle", url_of(v), "--signing-key", str(key_file), "--bus", router.endpoint, vehicle_id=2
        )
        assert code == 1
        assert lines["system id"].startswith("NO-GO") and "found heartbeat from 3" in lines["system id"]
        assert "expected 2 (the scenario id" in lines["system id"]
    finally:
        v.stop()


def test_roll_limit_too_small(router, key_file):
    v = vehicle()
    try:
        set_params(v, CN_ROLL_LFT_DEG=25.0)  # tighter than the scenario's 35 deg left
        code, lines, _ = preflight("--vehicle", url_of(v), "--signing-key", str(key_file), "--bus", router.endpoint)
        assert code == 1
        assert lines["roll limit"].startswith("NO-GO") and "CN_ROLL_LFT_DEG 25" in lines["roll limit"]
        assert "per side >= 35 left" in lines["roll limit"]
    finally:
        v.stop()


def test_speed_outside_the_airspeed_range(router, key_file, tmp_path):
    fast = tmp_path / "fast.toml"
    text = open(BUILTIN).read()
    speed = SCENARIO.vehicle(ID).speed_mps
    # aircraft 3's speed line is the third `speed =` of the file; make it twice the vehicle's cruise
    parts = text.split("speed = ")
    parts[ID] = f"{2 * speed:g}" + parts[ID][parts[ID].index("\n") :]
    fast.write_text("speed = ".join(parts))
    assert load_scenario(fast).vehicle(ID).speed_mps == 2 * speed
    v = vehicle()  # started from the real scenario: AIRSPEED_MAX is 1.5x its speed
    try:
        code, lines, _ = preflight(
            "--vehicle", url_of(v), "--signing-key", str(key_file), "--bus", router.endpoint, scenario=fast
        )
        assert code == 1
        assert lines["airspeed"].startswith("NO-GO") and f"AIRSPEED_MIN <= {2 * speed:g} m/s" in lines["airspeed"]
    finally:
        v.stop()


def test_no_fence(router, key_file):
    v = vehicle()
    try:
        set_params(v, FENCE_ENABLE=0.0)  # an operator switched the fence off
        code, lines, proc = preflight("--vehicle", url_of(v), "--signing-key", str(key_file), "--bus", router.endpoint)
        assert "FENCE_ENABLE 0" in lines["fence"]
        assert code == 1
        assert lines["fence"].startswith("NO-GO") and "expected FENCE_ENABLE 1" in lines["fence"]
    finally:
        v.stop()


def test_unsigned_over_serial(router, key_file, tmp_path):
    relay = PtyRelay(tmp_path, 57600)
    v = vehicle(signed=False, urls=(relay.url("vehicle"),))
    try:
        code, lines, proc = preflight(
            "--vehicle", relay.url("agent", form="comma"), "--signing-key", str(key_file), "--bus", router.endpoint
        )
        assert code == 1, proc.stdout
        assert lines["link"].startswith("GO") and f"{relay.path('agent')},57600" in lines["link"]
        assert lines["signing"].startswith("NO-GO")
        assert "frames unsigned, unsigned command answered" in lines["signing"]
        assert lines["GPS"].startswith("GO") and lines["home"].startswith("GO")  # the rest was read over serial
    finally:
        v.stop()
        relay.close()


def test_mission_start_refuses_before_its_first_command(router, tmp_path):
    v = vehicle(signed=False)
    try:
        cmd = [sys.executable, "-m", "mission.cli.start", "--scenario", BUILTIN, "--id", str(ID)]
        cmd += ["--vehicle", url_of(v), "--bus", router.endpoint, "--insecure", "--log-dir", str(tmp_path)]
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2 and proc.stdout == ""
        err = proc.stderr.strip().splitlines()
        assert [line for line in err if "NO-GO " in line and "signing" in line and "found" in line]  # its no-go line
        assert "preflight: NO-GO for aircraft 3" in err[-1] and "--skip-preflight" in err[-1]  # then the error
        assert "Traceback" not in proc.stderr
        assert v.mode_name == "FBWA" and not v.armed  # nothing was commanded
        assert v.stats()["link0_received"] > 0  # it did talk to the vehicle (read-only)
    finally:
        v.stop()
