"""MAVLink benchmarks (not a test): run `python bench/bench_mavlink.py [--quick]`.

1. Round trip telemetry -> setpoint through MavlinkVehicleLink on loopback (p50/p99): a probe
   vehicle sends ATTITUDE + GLOBAL_POSITION_INT, the agent loop wait_state() -> send_bank(),
   the probe times the SET_ATTITUDE_TARGET that comes back. Compared side by side with a bare
   pymavlink echo (same sockets, no link) to show what the link itself costs.
2. Setpoints/s one VehicleEndpoint (own process) sustains: a sender blasts SET_ATTITUDE_TARGET.
3. Mock vehicles one core runs at real time (50 Hz physics, 10 Hz streams + 1 Hz heartbeat,
   all telemetry really sent to a draining sink): N endpoints in one pinned process.
Every loop is bounded in count and in time. The machine is shared and noisy: medians of
repeated runs are printed.

``--json PATH`` figures: ``round_trip_us`` ``{"link"|"bare": {"p50", "p99"}}``,
``link_over_bare_p50``, ``setpoints_per_s``, ``setpoints_offered_per_s``, ``fleet`` ``{"N":
{"realtime_factor", "cpu_core_fraction", "msgs_per_s", "cpu_ms_per_vehicle_s"}}``,
``vehicles_per_core`` and ``check`` ``{"vehicles", "realtime_factor", "cpu_core_fraction"}``.
"""

import argparse
import math
import multiprocessing as mp
import os
import socket
import statistics
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _report import add_common_args, check_target, write_report  # noqa: E402

from mission.link import EnuFrame, MavlinkVehicleLink  # noqa: E402
from vehicles.backend import InitialState  # noqa: E402
from vehicles.mavlink_io import new_codec  # noqa: E402
from vehicles.mavlink_profile import mavlink as M  # noqa: E402

ORIGIN = EnuFrame(47.397742, 8.545594, 488.0)


def initial(i=0) -> InitialState:
    lat, lon, alt = ORIGIN.to_geodetic(50.0 * i, 0.0, 100.0)
    return InitialState(float(lat), float(lon), float(alt), 488.0, 0.0, 20.0, math.radians(35), math.radians(12))


def pack(codec, msg) -> bytes:
    buf = msg.pack(codec)
    codec.seq = (codec.seq + 1) % 256
    return bytes(buf)


def percentile(values, q):
    values = sorted(values)
    return values[min(len(values) - 1, int(q / 100 * len(values)))]


# --- 1. round trip ------------------------------------------------------------------------------
def round_trip(samples: int, use_link: bool, budget_s: float) -> list[float]:
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    probe.settimeout(1.0)
    port = probe.getsockname()[1]
    codec = new_codec(1, 1)
    stop = threading.Event()
    if use_link:
        link = MavlinkVehicleLink(f"udpout:127.0.0.1:{port}", 1, ORIGIN).open()

        def agent():
            last = None
            while not stop.is_set():
                try:
                    state = link.wait_state(newer_than_s=last, timeout_s=0.5)
                except Exception:
                    continue
                last = state.time_s
                link.send_bank(-0.1)
    else:
        echo = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        echo.settimeout(0.5)
        echo.sendto(b"hi", ("127.0.0.1", port))
        echo_codec = new_codec(1, 191)
        parser = new_codec(1, 191)

        def agent():
            while not stop.is_set():
                try:
                    data = echo.recv(4096)
                except OSError:
                    continue
                for msg in parser.parse_buffer(data) or []:
                    if msg.get_type() == "GLOBAL_POSITION_INT":
                        echo.sendto(
                            pack(
                                echo_codec,
                                M.MAVLink_set_attitude_target_message(0, 1, 1, 198, [1, 0, 0, 0], 0, 0, 0, 0),
                            ),
                            ("127.0.0.1", port),
                        )

    thread = threading.Thread(target=agent, daemon=True)
    thread.start()
    # learn the agent's address from its first datagram (its heartbeat, or the echo's hello)
    _, peer = probe.recvfrom(4096)
    heartbeat = pack(codec, M.MAVLink_heartbeat_message(1, 3, 1, 15, 4, 3))
    probe.sendto(heartbeat, peer)
    parser = new_codec(1, 1)
    rtts = []
    deadline = time.monotonic() + budget_s
    for i in range(samples + 20):
        if time.monotonic() > deadline:
            break
        if i % 10 == 0:
            probe.sendto(pack(codec, M.MAVLink_heartbeat_message(1, 3, 1, 15, 4, 3)), peer)
        att = pack(codec, M.MAVLink_attitude_message(i * 100, 0, 0, 0, 0, 0, 0))
        gpi = pack(
            codec, M.MAVLink_global_position_int_message(i * 100, 473977420, 85455940, 588000, 100000, 0, 2000, 0, 0)
        )
        t0 = time.perf_counter()
        probe.sendto(att, peer)
        probe.sendto(gpi, peer)
        got = False
        while not got:
            try:
                data, _ = probe.recvfrom(4096)
            except TimeoutError:
                break
            got = any(m.get_type() == "SET_ATTITUDE_TARGET" for m in parser.parse_buffer(data) or [])
        if got and i >= 20:  # first 20: warm-up
            rtts.append(time.perf_counter() - t0)
    stop.set()
    thread.join(1.0)
    if use_link:
        link.close()
    probe.close()
    return rtts


# --- 2. endpoint throughput ----------------------------------------------------------------------
def _endpoint_child(conn, signed):
    from vehicles.endpoint import VehicleEndpoint
    from vehicles.mock import MockBackend

    ep = VehicleEndpoint(
        MockBackend(initial()),
        system_id=1,
        urls=["udpin:127.0.0.1:0"],
        home=(ORIGIN.lat_deg, ORIGIN.lon_deg, 488.0),
        initial_mode="GUIDED",
    )
    conn.send(int(ep.addresses[0].rsplit(":", 1)[1]))
    stop = threading.Event()
    thread = threading.Thread(target=ep.run, args=(stop,), daemon=True)
    thread.start()
    conn.recv()  # "report"
    conn.send(ep.stats())
    stop.set()
    thread.join(2.0)


def throughput(seconds: float, max_messages: int) -> tuple[float, float]:
    ctx = mp.get_context("spawn")
    parent, child = ctx.Pipe()
    proc = ctx.Process(target=_endpoint_child, args=(child, False), daemon=True)
    proc.start()
    port = parent.recv()
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sender.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 1 << 20)
    codec = new_codec(1, 191)
    frames = [
        pack(
            codec,
            M.MAVLink_set_attitude_target_message(i, 1, 1, 198, [math.cos(0.05), math.sin(0.05), 0, 0], 0, 0, 0, 0),
        )
        for i in range(256)
    ]
    # Paced sender: offer slightly more than the endpoint can take, so we measure its ceiling
    sent = 0
    t0 = time.perf_counter()
    while sent < max_messages and time.perf_counter() - t0 < seconds:
        sender.sendto(frames[sent & 255], ("127.0.0.1", port))
        sent += 1
        if sent % 64 == 0:
            time.sleep(0.0005)
    elapsed = time.perf_counter() - t0
    time.sleep(0.3)  # let the endpoint drain its socket buffer
    parent.send("report")
    stats = parent.recv()
    proc.join(3.0)
    sender.close()
    return stats["setpoints_applied"] / elapsed, sent / elapsed


# --- 3. vehicles per core ------------------------------------------------------------------------
def _fleet_child(conn, n, sink_port, seconds):
    from vehicles.endpoint import VehicleEndpoint, serve_many
    from vehicles.mock import MockBackend

    eps = [
        VehicleEndpoint(
            MockBackend(initial(i)),
            system_id=i + 1,
            urls=[f"udpout:127.0.0.1:{sink_port}"],
            home=(ORIGIN.lat_deg, ORIGIN.lon_deg, 488.0),
            physics_hz=50.0,
        )
        for i in range(n)
    ]
    stop = threading.Event()
    timer = threading.Timer(seconds, stop.set)
    cpu0, wall0 = time.process_time(), time.perf_counter()
    timer.start()
    serve_many(eps, stop)
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0
    rtf = min(e.stats()["sim_time_s"] for e in eps) / wall
    sent = sum(e.stats()["link0_sent"] for e in eps)
    slips = sum(e.stats()["clock_slips"] for e in eps)
    vehicle_seconds = sum(e.stats()["sim_time_s"] for e in eps)
    conn.send((rtf, cpu / wall, sent / wall, slips, cpu / max(vehicle_seconds, 1e-9)))


def fleet(n: int, seconds: float):
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(("127.0.0.1", 0))
    sink.settimeout(0.2)
    stop = threading.Event()
    received = [0]

    def drain():
        while not stop.is_set():
            try:
                sink.recv(4096)
                received[0] += 1
            except OSError:
                pass

    threading.Thread(target=drain, daemon=True).start()
    ctx = mp.get_context("spawn")
    parent, child = ctx.Pipe()
    proc = ctx.Process(target=_fleet_child, args=(child, n, sink.getsockname()[1], seconds), daemon=True)
    proc.start()
    result = parent.recv() if parent.poll(seconds + 60) else (0.0, 0.0, 0.0, -1, float("nan"))
    proc.join(3.0)
    stop.set()
    sink.close()
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=3)
    add_common_args(parser)
    args = parser.parse_args()
    check_target(args.json)
    fig = {"fleet": {}}
    samples = 300 if args.quick else 1500
    reps = 1 if args.quick else args.repeats
    print(f"bench_mavlink: {os.cpu_count()} cpus, load {os.getloadavg()[0]:.1f}, repeats {reps}")

    link_p50, link_p99, raw_p50, raw_p99 = [], [], [], []
    for _ in range(reps):
        rtts = round_trip(samples, True, 30.0)
        link_p50.append(percentile(rtts, 50)), link_p99.append(percentile(rtts, 99))
        rtts = round_trip(samples, False, 30.0)
        raw_p50.append(percentile(rtts, 50)), raw_p99.append(percentile(rtts, 99))
    lp50, lp99 = statistics.median(link_p50) * 1e6, statistics.median(link_p99) * 1e6
    rp50, rp99 = statistics.median(raw_p50) * 1e6, statistics.median(raw_p99) * 1e6
    print(f"1. round trip telemetry -> setpoint, MavlinkVehicleLink: p50 {lp50:.0f} us, p99 {lp99:.0f} us")
    print(
        f"   bare pymavlink echo, same sockets:              p50 {rp50:.0f} us, p99 {rp99:.0f} us"
        f"  (link/bare p50 ratio {lp50 / rp50:.2f})"
    )
    fig["round_trip_us"] = {"link": {"p50": lp50, "p99": lp99}, "bare": {"p50": rp50, "p99": rp99}}
    fig["link_over_bare_p50"] = lp50 / rp50

    rates, offered = [], []
    for _ in range(reps):
        rate, offer = throughput(2.0 if args.quick else 4.0, 400_000)
        rates.append(rate), offered.append(offer)
    print(
        f"2. one endpoint sustains {statistics.median(rates):,.0f} SET_ATTITUDE_TARGET/s "
        f"(offered {statistics.median(offered):,.0f}/s; 50 Hz agent = {statistics.median(rates) / 50:,.0f}x headroom)"
    )
    fig["setpoints_per_s"] = statistics.median(rates)
    fig["setpoints_offered_per_s"] = statistics.median(offered)

    seconds = 3.0 if args.quick else 6.0
    print(
        "3. mock vehicles on one core (one thread; 50 Hz physics, 10 Hz x4 streams + GPS/time/heartbeat, sent to a sink):"
    )
    costs = []
    for n in (10, 30):
        runs = [fleet(n, seconds) for _ in range(reps)]
        rtf = statistics.median(r[0] for r in runs)
        cpu = statistics.median(r[1] for r in runs)
        msgs = statistics.median(r[2] for r in runs)
        cost = statistics.median(r[4] for r in runs)  # CPU s per simulated vehicle-second
        print(
            f"   N={n:3d}: real-time factor {rtf:.3f}, {100 * cpu:5.1f}% of a core, {msgs:7,.0f} msgs/s sent,"
            f" {1e3 * cost:.2f} ms CPU per vehicle-second"
        )
        costs.append(cost)
        fig["fleet"][str(n)] = {
            "realtime_factor": rtf,
            "cpu_core_fraction": cpu,
            "msgs_per_s": msgs,
            "cpu_ms_per_vehicle_s": 1e3 * cost,
        }
    if costs:
        per_vehicle = statistics.median(costs)
        capacity = int(0.9 / per_vehicle)  # keep 10% of the core for the loop's own jitter
        print(
            f"   CPU per real-time vehicle {100 * per_vehicle:.2f}% of a core (from CPU time, so other processes"
            " on this shared machine do not skew it)"
            f" -> about {capacity} vehicles per core"
        )
        runs = [fleet(capacity, seconds) for _ in range(reps)]
        rtf = statistics.median(r[0] for r in runs)
        cpu = statistics.median(r[1] for r in runs)
        print(
            f"   check N={capacity}: real-time factor {rtf:.3f} at {100 * cpu:.0f}% of a core"
            f" (below 1.0 here means the shared machine did not give us the core)"
        )
        fig["vehicles_per_core"] = capacity
        fig["check"] = {"vehicles": capacity, "realtime_factor": rtf, "cpu_core_fraction": cpu}
    write_report(args.json, "bench_mavlink", fig, args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
