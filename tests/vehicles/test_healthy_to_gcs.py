"""Ground stations we did not write see a healthy aircraft (docs/reference/arduplane.md,
SYS_STATUS): MAVProxy, started as a user starts it against `mission vehicle --backend mock`,
announces no false alarm (it said "fence breach" on connect while the geofence health bit was
clear without a fence), and MAVSDK's health checks all pass."""

import shutil
import socket
import subprocess
import time

import pytest

from .vehicle_process import vehicle_process

pytestmark = pytest.mark.integration
MAVPROXY = shutil.which("mavproxy.py")
# What MAVProxy prints about a vehicle in trouble; none of it may appear for a healthy one.
ALARMS = ("fence breach", "Failsafe", "FAILSAFE", "EKF", "PreArm", "unhealthy", "Bad ", "Traceback", "link 1 down")
WATCH_S = 6.0  # MAVProxy's fence module reacts to the first SYS_STATUS (10 Hz): seconds are plenty


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def mavproxy_output(port: int, cwd, after: str = "online system 1") -> list[str]:
    """MAVProxy listening on ``port`` (``--daemon --non-interactive``): its output lines until
    ``WATCH_S`` seconds after it printed ``after``."""
    proc = subprocess.Popen(
        [MAVPROXY, f"--master=udpin:127.0.0.1:{port}", "--daemon", "--non-interactive"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        cwd=cwd,
    )
    lines: list[str] = []
    try:
        import threading

        threading.Thread(target=lambda: lines.extend(line.rstrip() for line in proc.stdout), daemon=True).start()
        deadline = time.monotonic() + 30.0
        while not any(after in line for line in lines):
            assert time.monotonic() < deadline and proc.poll() is None, f"MAVProxy never said {after!r}: {lines}"
            time.sleep(0.05)
        time.sleep(WATCH_S)
    finally:
        proc.kill()  # its shell ignores SIGTERM
        proc.wait(timeout=10)
    return list(lines)


@pytest.mark.skipif(MAVPROXY is None, reason="MAVProxy (pip install MAVProxy) is the third-party ground station")
@pytest.mark.parametrize("scenario", ["realistic.toml", "fenced.toml"])
def test_mavproxy_announces_no_false_alarm(tmp_path, scenario):
    port = free_udp_port()
    mavlink = ["--backend", "mock", "--mavlink", f"udpout:127.0.0.1:{port}"]
    with vehicle_process(*mavlink, scenario=scenario, vehicle_id=1):
        lines = mavproxy_output(port, tmp_path)
    assert any("Mode FBWA" in line for line in lines), lines
    assert any("fence present" in line for line in lines), lines  # true: FENCE_TYPE names limits
    alarms = [line for line in lines if any(a in line for a in ALARMS)]
    assert alarms == [], lines


def test_mavsdk_sees_the_same_health():
    mavsdk = pytest.importorskip("mavsdk", reason="MAVSDK-Python (pip install mavsdk) is the third-party client")
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.telemetry import Telemetry

    with vehicle_process("--backend", "mock", scenario="realistic.toml", vehicle_id=1) as (_proc, port, _line):
        sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        try:
            assert sdk.add_any_connection(f"udpout://127.0.0.1:{port}") == mavsdk.ConnectionResult.SUCCESS
            system = sdk.first_autopilot(10.0)
            assert system is not None, "MAVSDK found no autopilot"
            telemetry = Telemetry(system)
            deadline = time.monotonic() + 15.0
            while not telemetry.health_all_ok():
                assert time.monotonic() < deadline, f"MAVSDK health not all ok: {vars_of(telemetry.health())}"
                time.sleep(0.1)
            health = telemetry.health()
            assert health.is_global_position_ok and health.is_home_position_ok and health.is_armable
        finally:
            sdk.destroy()


def vars_of(obj) -> dict:
    return {n: getattr(obj, n) for n in dir(obj) if n.startswith("is_")}
