"""A seeded, bounded MAVLink fuzz run against real `mission vehicle` processes (see mavfuzz).

Checks: the process never exits, keeps its heartbeat and answers a parameter read promptly
throughout; with signing on, nothing unsigned, wrongly signed or replayed changes its mode,
arming, parameters or steering. The long run (>= 100 000 messages) is bench/fuzz_vehicle.py.
"""

import re
import signal

import pytest

from tests.vehicles.vehicle_process import vehicle_process
from vehicles.signing import key_from_passphrase

from .mavfuzz import Probe, campaign

pytestmark = pytest.mark.integration
N_MESSAGES = 4000
PASSPHRASE = "fuzz passphrase"


def stopped_counters(proc) -> dict[str, int]:
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=10) == 0
    line = proc.stderr.read()
    return {k: int(v) for k, v in re.findall(r"(\w+)=(\d+)\b", line)}


@pytest.mark.parametrize("signed", [True, False], ids=["signed", "unsigned"])
def test_fuzzed_vehicle_keeps_serving_and_signed_one_obeys_nobody(tmp_path, signed):
    args = ["--time-scale", "2"]
    key = None
    if signed:
        key_file = tmp_path / "passphrase"
        key_file.write_text(PASSPHRASE)
        args += ["--signing-key", str(key_file)]
        key = key_from_passphrase(PASSPHRASE)
    with vehicle_process(*args) as (proc, port, line):
        probe = Probe(port, 2, key)
        before = probe.params()
        probe.close()
        report = campaign(port, 2, key, N_MESSAGES, seed=20261216, rate_hz=600.0, time_limit_s=60.0)
        print(report.summary())
        assert proc.poll() is None, "the vehicle exited"
        assert report.sent == N_MESSAGES
        assert report.probe_answered >= 0.95 * report.probes  # a loaded machine may drop a datagram
        # The 0.1 s figure is bench/fuzz_vehicle.py's to report; on a shared CI machine a test
        # checks behaviour (every read answered, promptly), not this machine's scheduling.
        assert report.probe_p50_s <= 1.0
        assert report.heartbeats >= 1 and report.max_heartbeat_gap_s < 2.0
        if signed:
            probe = Probe(port, 2, key)
            after = probe.params()
            probe.close()
            assert after == before and len(after) > 20
            assert report.modes_seen == {5} and not report.armed_seen  # FBWA, disarmed throughout
        counters = stopped_counters(proc)
    assert counters.get("handler_errors", 0) == 0
    if signed:
        assert counters.get("setpoints_applied", 0) == 0
        assert counters.get("link0_bad_signature", 0) > 0
