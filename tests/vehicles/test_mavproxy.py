"""MAVProxy (a ground station we did not write) against `mission vehicle`: it connects with and
without the signing passphrase, sees the fence as it is (no false "fence breach" on connect),
and can switch the aircraft to RTL and back; without the passphrase it commands nothing and
sees only heartbeats (a signed vehicle's udpin sends telemetry to signed stations only)."""

import shutil
import subprocess
import threading
import time

import pytest

from tests.link.raw_station import RawStation

from .vehicle_process import vehicle_process

pytestmark = pytest.mark.integration
MAVPROXY = shutil.which("mavproxy.py")
PASSPHRASE = "mavproxy-passphrase"  # MAVProxy takes one word
MODULES = "signing,mode,param,fence,cmdlong,arm"


class MavProxy:
    """MAVProxy's interactive shell on a pipe: commands in, every output line collected."""

    def __init__(self, port: int, cwd):
        self.proc = subprocess.Popen(
            [MAVPROXY, f"--master=udpout:127.0.0.1:{port}", "--nowait", f"--default-modules={MODULES}"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            cwd=cwd,  # it writes mav.tlog and mav.parm where it runs
        )
        self.lines: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.append(line.rstrip())

    def send(self, command: str) -> None:
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def expect(self, text: str, timeout_s: float = 15.0) -> str:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            found = [line for line in self.lines if text in line]
            if found:
                return found[0]
            time.sleep(0.05)
        raise AssertionError(f"MAVProxy never said {text!r}; it said: {self.lines[-20:]}")

    def close(self) -> None:
        self.proc.kill()  # its interactive shell ignores SIGTERM
        self.proc.wait(timeout=10)


def wait_mode(watcher: RawStation, number: int, timeout_s: float = 10.0):
    """The watcher is unsigned: a signed vehicle answers each of its heartbeats with one of its own."""
    deadline = time.monotonic() + timeout_s
    while True:
        heartbeat = watcher.hello()
        if heartbeat.custom_mode == number or time.monotonic() > deadline:
            return heartbeat


@pytest.mark.skipif(MAVPROXY is None, reason="MAVProxy (pip install MAVProxy) is the third-party ground station")
@pytest.mark.parametrize("signed", [False, True], ids=["unsigned", "signed"])
def test_mavproxy_sees_the_fence_truthfully_and_switches_rtl_and_back(tmp_path, signed):
    args = ["--time-scale", "2", "--hold-until-armed"]
    if signed:
        (tmp_path / "key").write_text(PASSPHRASE + "\n")
        args += ["--signing-key", str(tmp_path / "key")]
    with vehicle_process(*args, scenario="fenced.toml", vehicle_id=1) as (proc, port, line):
        assert "fence on" in line
        watcher = RawStation(port)  # unsigned: a signed vehicle answers its heartbeats, nothing more
        watcher.hello()
        mp = MavProxy(port, tmp_path)
        try:
            mp.expect("online system 1")  # signed or not: heartbeats reach a station without the key
            if signed:
                mp.send("mode RTL")  # no key yet: refused silently, as ArduPilot does
                time.sleep(1.5)
                assert watcher.hello().custom_mode == 5
                mp.send(f"signing key {PASSPHRASE}")
                mp.expect("Setup signing key")
            mp.expect("fence enabled")  # telemetry (SYS_STATUS): to signed stations only, where signing is on
            mp.send("mode RTL")
            wait_mode(watcher, 11)
            mp.expect("Mode RTL")
            mp.send("mode GUIDED")
            wait_mode(watcher, 15)
            time.sleep(1.0)  # a few SYS_STATUS more
            assert not [line for line in mp.lines if "fence breach" in line], mp.lines
        finally:
            mp.close()
            watcher.close()
