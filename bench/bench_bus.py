"""Swarm bus benchmark (not a test): latency, throughput, N-session all-to-all at 20 Hz.

    python bench/bench_bus.py [--sizes 2,10,20,35,50] [--duration 5] [--repeats 3] [--quick] [--json PATH]

Every figure is measured through a `mission bus` router subprocess on 127.0.0.1, with each
session in its own process (as aircraft are). Repeated measurements are reported as medians:
the machine is shared and noisy.

1. One-way latency publisher -> router -> subscriber, in two processes, stamped with
   CLOCK_MONOTONIC (system-wide on Linux): raw zenoh bytes (blocking recv) side by side with the
   SwarmBus path (validate + encode + put, then poll + strict decode).
2. Messages/s: one SwarmBus publisher flooding, one subscriber draining.
3. N sessions x 20 Hz all-to-all: delivery ratio (accepted / published by the others) and CPU
   per session (user + sys time of its process over the run / wall time), plus the router's CPU.
4. Signed state (no network, CPU time of this process): Ed25519 sign of one state message (the
   sender's cost) and a receiver's whole ingest (verify + decode + checks) signed vs unsigned,
   and what that makes at 50 aircraft x 20 Hz (``--sign-only``: only this).

``--json`` figures: ``latency_us`` ``{"raw"|"bus": {"p50", "p99"}}``, ``bus_over_raw_p50``,
``flood`` ``{"published_per_s", "delivered_ratio"}``, ``mesh`` ``{"N": {"delivery_ratio",
"cpu_per_session", "late_tick_fraction", "router_cpu_fraction", "dropped"}}`` (medians),
``signing`` ``{"sign_us", "ingest_unsigned_us", "ingest_signed_us", "verify_us", "sender_core_50x20",
"all_ears_core_50x20", "swarm_cores_50x20"}`` (per message, CPU µs; fractions of one core).
"""

from __future__ import annotations

import argparse
import json
import resource
import signal
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path

from _report import add_common_args, check_target, write_report
from _report import cpu_s as proc_cpu_s

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import msgspec  # noqa: E402
import zenoh  # noqa: E402

from mission.bus import BusConfig, StateMessage, SwarmBus  # noqa: E402
from mission.bus.config import session_config  # noqa: E402

SWARM = "bench"
SETTLE_S = 1.0


def state(aircraft_id: int, time_s: float) -> StateMessage:
    return StateMessage(
        id=aircraft_id, role="leader", time_s=time_s, x_m=20.0, y_m=-3.0, lat_deg=47.39, lon_deg=8.54, alt_m=588.0,
        gamma_rad=1.2, speed_mps=28.0, turn_rate_radps=1.4, out_neighbour=None, hops=0, root_leader=aircraft_id,
    )  # fmt: skip


def cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def pct(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


# -- worker processes (this file re-run with a role) ----------------------------------------------


def worker_latency_sub(endpoint: str, mode: str, count: int) -> dict:
    lat = []
    if mode == "raw":
        with zenoh.open(session_config(BusConfig(swarm=SWARM, connect=(endpoint,)))) as session:
            sub = session.declare_subscriber(f"circumnav/{SWARM}/raw", zenoh.handlers.RingChannel(1))
            token = session.liveliness().declare_token(f"circumnav/{SWARM}/99/alive")  # "ready"
            for sample in sub:
                t_sent = float(sample.payload.to_bytes())
                if t_sent < 0:
                    break
                lat.append(time.monotonic() - t_sent)
            token.undeclare()
    else:
        with SwarmBus(BusConfig(swarm=SWARM, connect=(endpoint,)), own_id=99, listen_all=False) as bus:
            bus.follow(1)
            last = 0
            while True:
                bus.poll()
                heard = bus.latest(1)
                if heard is not None and heard.msg.seq != last:
                    last = heard.msg.seq
                    if heard.msg.time_s == 0.0:
                        break
                    lat.append(time.monotonic() - heard.msg.time_s)
    return {"latency_s": lat}


def worker_flood_sub(endpoint: str, duration: float) -> dict:
    with SwarmBus(BusConfig(swarm=SWARM, connect=(endpoint,), state_ring=65536), own_id=99) as bus:
        first = None
        while True:
            bus.poll()
            heard = bus.latest(1)
            if heard is not None:
                first = first or time.monotonic()
                if heard.msg.time_s == 0.0:
                    break
            time.sleep(0.001)
        stats = bus.stats
        return {"accepted": stats.accepted, "ring_full": stats.ring_full, "dropped": stats.dropped_total}


def worker_mesh(endpoint: str, aircraft_id: int, n: int, duration: float, rate: float) -> dict:
    period = 1.0 / rate
    with SwarmBus(BusConfig(swarm=SWARM, connect=(endpoint,)), own_id=aircraft_id) as bus:
        if not bus.wait_until(lambda b: len(b.alive_ids()) >= n, 120.0, period_s=0.05):
            return {"error": "not all sessions appeared"}
        # Routes to the last sessions to join reach every client a little after their tokens do;
        # an agent publishes continuously so that does not matter, but it would skew the ratio.
        bus.wait_until(lambda b: False, SETTLE_S, period_s=period)
        # Peers that started earlier may already be publishing: count every accepted state.
        cpu0, t0 = cpu_s(), time.monotonic()
        published, late = 0, 0
        next_tick = t0
        while True:
            now = time.monotonic()
            if now >= t0 + duration:
                break
            bus.publish_state(state(aircraft_id, now))
            published += 1
            bus.poll()
            next_tick += period
            slack = next_tick - time.monotonic()
            if slack > 0:
                time.sleep(slack)
            else:
                late += 1
        grace_end = time.monotonic() + 2.0  # let the others finish their last messages
        while time.monotonic() < grace_end:
            bus.poll()
            time.sleep(period)
        return {
            "id": aircraft_id,
            "published": published,
            "accepted": bus.stats.accepted,
            "dropped": bus.stats.dropped_total,
            "ring_full": bus.stats.ring_full,
            "late_ticks": late,
            "cpu_fraction": (cpu_s() - cpu0) / (time.monotonic() - t0),
        }


# -- orchestration ----------------------------------------------------------------------------------


def spawn(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, __file__, *args], stdout=subprocess.PIPE, text=True, cwd=REPO)


def result_of(proc: subprocess.Popen, timeout: float) -> dict:
    out, _ = proc.communicate(timeout=timeout)
    return json.loads(out.strip().splitlines()[-1])


def start_router() -> tuple[subprocess.Popen, str]:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    endpoint = f"tcp/127.0.0.1:{port}"
    proc = subprocess.Popen(
        [sys.executable, "-m", "mission.cli.bus", "--listen", endpoint, "--insecure"],
        stdout=subprocess.PIPE,
        text=True,
        cwd=REPO,
    )
    if "listening on" not in (proc.stdout.readline() or ""):
        raise SystemExit("mission bus did not start")
    return proc, endpoint


def wait_alive(bus: SwarmBus, aircraft_id: int, present: bool = True) -> None:
    if not bus.wait_until(lambda b: (aircraft_id in b.alive_ids()) == present, 60.0):
        raise SystemExit(f"session {aircraft_id} did not {'appear' if present else 'leave'}")


def bench_latency(endpoint: str, count: int, rate: float) -> dict:
    out = {}
    with SwarmBus(BusConfig(swarm=SWARM, connect=(endpoint,)), own_id=1) as bus:
        for mode in ("raw", "bus"):
            sub = spawn("_latency_sub", endpoint, mode, str(count))
            wait_alive(bus, 99)
            time.sleep(0.2)  # subscriber declared before its token; give the router a moment for routes
            with zenoh.open(session_config(BusConfig(swarm=SWARM, connect=(endpoint,)))) as raw:
                for _ in range(count):
                    if mode == "raw":
                        raw.put(f"circumnav/{SWARM}/raw", repr(time.monotonic()).encode())
                    else:
                        bus.publish_state(state(1, time.monotonic()))
                    time.sleep(1.0 / rate)
                for _ in range(20):  # the end mark; repeated because a ring may overwrite one
                    if mode == "raw":
                        raw.put(f"circumnav/{SWARM}/raw", b"-1")
                    else:
                        bus.publish_state(state(1, 0.0))
                    time.sleep(0.01)
            lat = result_of(sub, 60)["latency_s"]
            out[mode] = {"n": len(lat), "p50_us": 1e6 * pct(lat, 0.5), "p99_us": 1e6 * pct(lat, 0.99)}
            wait_alive(bus, 99, present=False)
    return out


def bench_flood(endpoint: str, duration: float) -> dict:
    with SwarmBus(BusConfig(swarm=SWARM, connect=(endpoint,)), own_id=1) as bus:
        sub = spawn("_flood_sub", endpoint, str(duration))
        wait_alive(bus, 99)
        time.sleep(0.2)
        sent, t0 = 0, time.monotonic()
        while time.monotonic() - t0 < duration:
            bus.publish_state(state(1, 1.0 + sent))
            sent += 1
        elapsed = time.monotonic() - t0
        for _ in range(20):
            bus.publish_state(state(1, 0.0))
            time.sleep(0.01)
        got = result_of(sub, 60)
    return {"published_per_s": sent / elapsed, "delivered_ratio": (got["accepted"] - 1) / sent, **got}


def bench_signing(n: int) -> dict:
    """Per-message CPU cost of signed state (see the module docstring, 4.)."""
    import tempfile
    import types

    from mission.bus import Inbox
    from mission.bus.message import encode
    from mission.bus.secure import make_deployment
    from mission.bus.trust import load_trust

    keys = BusConfig(swarm=SWARM).keys
    with tempfile.TemporaryDirectory() as tmp:
        d = make_deployment(types.SimpleNamespace(ids=(1, 2)), Path(tmp) / "keys", swarm=SWARM, keep_ca_key=False)
        signer = load_trust(d.host_dir(2), own_id=2).signer
        verifier = load_trust(d.host_dir(1), own_id=1).verifier()
    key = keys.state(2)
    bodies = [encode(msgspec.structs.replace(state(2, 0.05 * k), seq=k + 1, nonce=7)) for k in range(n)]
    wall = time.time()
    t = cpu_s()
    sealed = [signer.seal(key, b, wall) for b in bodies]
    sign_us = (cpu_s() - t) / n * 1e6

    def ingest_us(inbox, payloads) -> float:
        start = cpu_s()
        for k, p in enumerate(payloads):
            inbox.ingest(key, p, 0.05 * k, wall_s=wall)
        assert inbox.accepted == n, inbox.stats()
        return (cpu_s() - start) / n * 1e6

    plain = ingest_us(Inbox(keys, own_id=1), bodies)
    signed = ingest_us(Inbox(keys, own_id=1, verifier=verifier), sealed)
    per_s = 20.0
    return {
        "sign_us": sign_us,
        "ingest_unsigned_us": plain,
        "ingest_signed_us": signed,
        "verify_us": signed - plain,
        "sender_core_50x20": sign_us * per_s * 1e-6,  # one aircraft publishing at 20 Hz
        "all_ears_core_50x20": (signed - plain) * 49 * per_s * 1e-6,  # one listening to all 49 others
        "swarm_cores_50x20": (sign_us + (signed - plain)) * 50 * per_s * 1e-6,  # everyone hears one neighbour
    }


def bench_mesh(endpoint: str, router_pid: int, n: int, duration: float, rate: float) -> dict:
    router_cpu0, t0 = proc_cpu_s(router_pid), time.monotonic()
    workers = [spawn("_mesh", endpoint, str(i), str(n), str(duration), str(rate)) for i in range(1, n + 1)]
    results = [result_of(w, 300) for w in workers]
    router_cpu = (proc_cpu_s(router_pid) - router_cpu0) / (time.monotonic() - t0)
    if any("error" in r for r in results):
        return {"n": n, "error": [r["error"] for r in results if "error" in r][0]}
    published = {r["id"]: r["published"] for r in results}
    expected = sum(sum(published.values()) - published[r["id"]] for r in results)
    return {
        "n": n,
        "delivery_ratio": sum(r["accepted"] for r in results) / expected,
        "cpu_per_session_median": statistics.median(r["cpu_fraction"] for r in results),
        "late_tick_fraction": sum(r["late_ticks"] for r in results) / sum(published.values()),
        "dropped": sum(r["dropped"] for r in results),
        "ring_full": sum(r["ring_full"] for r in results),
        "worst_receiver": min(r["accepted"] / (sum(published.values()) - published[r["id"]]) for r in results),
        "router_cpu_fraction": router_cpu,
    }


def main() -> int:
    if len(sys.argv) > 1 and sys.argv[1].startswith("_"):
        role, args = sys.argv[1], sys.argv[2:]
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        if role == "_latency_sub":
            result = worker_latency_sub(args[0], args[1], int(args[2]))
        elif role == "_flood_sub":
            result = worker_flood_sub(args[0], float(args[1]))
        else:
            result = worker_mesh(args[0], int(args[1]), int(args[2]), float(args[3]), float(args[4]))
        print(json.dumps(result), flush=True)
        return 0

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", default="2,10,20,35,50", help="session counts for the all-to-all run")
    parser.add_argument("--duration", type=float, default=5.0, help="s of publishing per all-to-all run")
    parser.add_argument("--rate", type=float, default=20.0, help="Hz per session in the all-to-all run")
    parser.add_argument("--repeats", type=int, default=3, help="repeats of each measurement (medians reported)")
    parser.add_argument("--latency-count", type=int, default=1000)
    parser.add_argument("--sign-only", action="store_true", help="only the signed-state cost (4.), no router")
    add_common_args(parser)
    args = parser.parse_args()
    check_target(args.json)
    if args.quick:
        args.sizes, args.duration, args.repeats, args.latency_count = "2,5", 1.5, 1, 200
    sizes = [int(s) for s in args.sizes.split(",")]
    fig = {"latency_us": {}, "mesh": {}}
    sign = [bench_signing(500 if args.quick else 3000) for _ in range(args.repeats)]
    fig["signing"] = {k: statistics.median(r[k] for r in sign) for k in sign[0]}
    s = fig["signing"]
    print(
        f"signed state, CPU per message: sign {s['sign_us']:.1f} us; receive {s['ingest_unsigned_us']:.1f} us "
        f"unsigned -> {s['ingest_signed_us']:.1f} us signed (verify +{s['verify_us']:.1f} us). At 50 x 20 Hz: "
        f"{100 * s['sender_core_50x20']:.2f}% of a core per sender, {100 * s['all_ears_core_50x20']:.1f}% for one "
        f"that hears all 49, {s['swarm_cores_50x20']:.2f} cores for the swarm hearing one neighbour each"
    )
    if args.sign_only:
        write_report(args.json, "bench_bus", fig, args.quick)
        return 0

    router, endpoint = start_router()
    try:
        lat = [bench_latency(endpoint, args.latency_count, 200.0) for _ in range(args.repeats)]
        print("one-way latency via router (median of repeats):")
        for mode in ("raw", "bus"):
            p50 = statistics.median(r[mode]["p50_us"] for r in lat)
            p99 = statistics.median(r[mode]["p99_us"] for r in lat)
            print(f"  {mode:>3}: p50 {p50:7.1f} us  p99 {p99:7.1f} us  ({lat[0][mode]['n']} msgs x {args.repeats})")
            fig["latency_us"][mode] = {"p50": p50, "p99": p99}
        ratio = statistics.median(r["bus"]["p50_us"] / r["raw"]["p50_us"] for r in lat)
        print(f"  SwarmBus / raw zenoh p50 ratio: {ratio:.2f}")
        fig["bus_over_raw_p50"] = ratio

        flood = [bench_flood(endpoint, 2.0) for _ in range(args.repeats)]
        fig["flood"] = {k: statistics.median(f[k] for f in flood) for k in ("published_per_s", "delivered_ratio")}
        print(
            f"throughput: {fig['flood']['published_per_s']:,.0f} msgs/s published, "
            f"delivered ratio {fig['flood']['delivered_ratio']:.4f} (median of {args.repeats})"
        )

        print(f"all-to-all at {args.rate:g} Hz, {args.duration:g} s, one process per session:")
        print("     N  delivered  cpu/session  late ticks  router cpu  dropped")
        for n in sizes:
            runs = [bench_mesh(endpoint, router.pid, n, args.duration, args.rate) for _ in range(args.repeats)]
            runs = [r for r in runs if "error" not in r] or runs
            if "error" in runs[0]:
                print(f"  {n:4d}  error: {runs[0]['error']}")
                fig["mesh"][str(n)] = {"error": runs[0]["error"]}
                continue
            med = {k: statistics.median(r[k] for r in runs) for k in runs[0] if k != "n"}
            fig["mesh"][str(n)] = {
                "delivery_ratio": med["delivery_ratio"],
                "cpu_per_session": med["cpu_per_session_median"],
                "late_tick_fraction": med["late_tick_fraction"],
                "router_cpu_fraction": med["router_cpu_fraction"],
                "dropped": med["dropped"],
            }
            print(
                f"  {n:4d}  {100 * med['delivery_ratio']:8.2f}%  {100 * med['cpu_per_session_median']:9.1f}%"
                f"  {100 * med['late_tick_fraction']:8.2f}%  {100 * med['router_cpu_fraction']:8.1f}%  {med['dropped']:7.0f}"
            )
    finally:
        router.send_signal(signal.SIGTERM)
        router.wait(10)
    write_report(args.json, "bench_bus", fig, args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
