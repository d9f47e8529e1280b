"""Long MAVLink fuzz run against `mission vehicle` processes (not a test): run
`python bench/fuzz_vehicle.py [--messages 100000] [--backends mock,jsbsim] [--quick]`.

For each backend, one signed vehicle process (the fuzzer has no key, except for replays of the
controller's own stream with stale timestamps) takes ``--messages`` frames from the seeded
generator of tests/fuzz/mavfuzz.py (random types and fields, MAVLink 1 and 2, wrong keys,
replays, garbage, bit flips, cuts) while a signed probe reads a parameter every 50 ms and
watches the heartbeat. Printed per backend: messages by kind, exits (must be 0), probe answers
and their latency (share within 0.1 s), the longest heartbeat gap, and every change of mode,
arming, parameters or steering (must all be 0 with signing on). Bounded: --time-limit per backend.

JSON (``--json PATH``): ``{"<backend>": {"sent", "by_encoding", "exits", "probes",
"probes_answered", "probe_p50_ms", "probe_max_ms", "within_100ms", "max_heartbeat_gap_s",
"mode_changes", "armed", "param_changes", "setpoints_applied", "handler_errors",
"bad_signature", "unsigned_rejected"}}``.
"""

import argparse
import re
import signal
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _report import add_common_args, check_target, write_report  # noqa: E402

from tests.fuzz.mavfuzz import Probe, campaign  # noqa: E402
from tests.vehicles.vehicle_process import vehicle_process  # noqa: E402
from vehicles.signing import key_from_passphrase  # noqa: E402

PASSPHRASE = "bench fuzz passphrase"
SCENARIO = {"mock": ("case1.toml", 2), "jsbsim": ("jsbsim_pair.toml", 1)}
CONFIG = Path(__file__).resolve().parents[1] / "config"


def without_fence(name: str, tmp: Path) -> Path:
    """The scenario without its [safety] table: the vehicle's own (correct) RTL on a fence breach
    would be a mode change the fuzzer did not cause. Physics runs (no hold) for the whole run."""
    out, skip = [], False
    for line in (CONFIG / name).read_text().splitlines():
        if line.startswith("["):
            skip = line.split("#")[0].strip() == "[safety]"
        if not skip:
            out.append(line)
    path = tmp / name
    path.write_text("\n".join(out) + "\n")
    return path


def run_backend(backend: str, n: int, seed: int, rate_hz: float, time_limit_s: float) -> dict:
    scenario, vid = SCENARIO[backend]
    key = key_from_passphrase(PASSPHRASE)
    with tempfile.TemporaryDirectory(prefix="fuzz-vehicle-") as tmp:
        key_file = Path(tmp) / "key"
        key_file.write_text(PASSPHRASE)
        args = ["--backend", backend, "--time-scale", "1", "--signing-key", str(key_file)]
        path = without_fence(scenario, Path(tmp))
        with vehicle_process(*args, scenario=str(path), vehicle_id=vid, ready_timeout_s=60.0) as (proc, port, _):
            probe = Probe(port, vid, key)
            before = probe.params()
            probe.close()
            report = campaign(port, vid, key, n, seed=seed, rate_hz=rate_hz, time_limit_s=time_limit_s)
            exits = 0 if proc.poll() is None else 1
            probe = Probe(port, vid, key)
            after = probe.params()
            probe.close()
            counters = {}
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
                rc = proc.wait(timeout=20)
                exits += rc != 0
                counters = {k: int(v) for k, v in re.findall(r"(\w+)=(\d+)\b", proc.stderr.read())}
    changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k))
    return {
        "sent": report.sent,
        "by_encoding": report.by_encoding,
        "exits": exits,
        "probes": report.probes,
        "probes_answered": report.probe_answered,
        "probe_p50_ms": report.probe_p50_s * 1e3,
        "probe_max_ms": report.probe_max_s * 1e3,
        "within_100ms": report.within(0.1),
        "max_heartbeat_gap_s": report.max_heartbeat_gap_s,
        "mode_changes": len(report.modes_seen) - 1,
        "armed": report.armed_seen,
        "param_changes": len(changed),
        "params_compared": len(before),
        "setpoints_applied": counters.get("setpoints_applied", 0),
        "handler_errors": counters.get("handler_errors", 0),
        "bad_signature": counters.get("link0_bad_signature", 0),
        "unsigned_rejected": counters.get("unsigned_rejected", 0),
        "summary": report.summary(),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--messages", type=int, default=100_000)
    ap.add_argument("--backends", default="mock,jsbsim")
    ap.add_argument("--seed", type=int, default=20261216)
    ap.add_argument("--rate", type=float, default=2000.0, help="frames per second offered")
    ap.add_argument("--time-limit", type=float, default=300.0, help="wall seconds per backend at most")
    add_common_args(ap)
    args = ap.parse_args()
    check_target(args.json)
    n = 3000 if args.quick else args.messages
    figures = {}
    for backend in args.backends.split(","):
        r = run_backend(backend, n, args.seed, args.rate, args.time_limit)
        figures[backend] = {k: v for k, v in r.items() if k != "summary"}
        print(f"{backend}: {r['summary']}")
        print(
            f"{backend}: exits {r['exits']}, changes with signing on: mode {r['mode_changes']}, armed {r['armed']}, "
            f"params {r['param_changes']} of {r['params_compared']}, setpoints applied {r['setpoints_applied']}; "
            f"handler errors {r['handler_errors']}, bad signatures {r['bad_signature']}, "
            f"unsigned rejected {r['unsigned_rejected']}",
            flush=True,
        )
    write_report(args.json, "fuzz_vehicle", figures, args.quick)


if __name__ == "__main__":
    main()
