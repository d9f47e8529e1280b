"""Flood benchmark: a rogue peer puts 10 000 msgs/s on an --insecure bus; the swarm must not care.

Flies Case 1 (five mock aircraft, real zenoh router, real processes) twice with the same
settings: once clean, once with a rogue client session flooding every aircraft's state key
from the moment the formation has settled to the end of the flight. The flood mixes what an
attacker on an open bus would send: well-formed states under a fresh random session and huge
seq (plausible to the wire, refused by the session rules), states of an aircraft the scenario
does not have, and garbage. It is bounded in count (rate x seconds) and in time (it stops with
the flight at the latest).

Per run: converged, each aircraft's out-neighbour and final radius, deadlines met (setpoint out
before the next telemetry sample) and skipped ticks, agent CPU (utime + stime from /proc over
the flight, % of one core), and the drops the agents counted. The two runs should agree on the
result and the deadlines; the CPU difference is the price of refusing the flood.

Usage: python bench/bench_flood.py [--rate 10000] [--seconds 60] [--time-scale 5] [--quick] [--json PATH]
       python bench/bench_flood.py --mavlink [--rate 2000] [--seconds 30] [--quick] [--json PATH]
       (a signed vehicle's MAVLink sockets flooded by strangers: bench/_mavlink_flood.py)

``--json`` figures: ``clean`` and ``flood`` (each ``converged``, ``graph`` {id: out}, ``radius``
{id: m}, ``deadlines_met`` {id}, ``skipped_fraction`` {id}, ``cpu_agent_pct`` {id},
``bus_dropped`` {reason: total over agents}), ``rogue`` (``sent``, ``seconds``, ``rate``,
``cpu_pct``), ``same_result`` (bool).
"""

from __future__ import annotations

import argparse
import json
import os
import secrets
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _report import add_common_args, check_target, cpu_s, write_report

from mission.plan import build_plan
from mission.report import summarise
from mission.scenario import load_scenario
from mission.swarm.run import Swarm, SwarmOptions

ROOT = Path(__file__).resolve().parents[1]
CASE1 = ROOT / "config" / "case1.toml"
FORMED_S = 5.0  # vehicle seconds: the flood starts once the graph has formed
BATCH = 50  # puts per pacing step


# -- the rogue --------------------------------------------------------------------------------------


def rogue(endpoint: str, swarm: str, rate: float, seconds: float, ids: list[int]) -> int:
    """Flood ``swarm``'s state keys at ``rate`` puts/s for at most ``seconds`` (or until SIGTERM)."""
    import zenoh

    from mission.bus import StateMessage, encode
    from mission.bus.config import BusConfig, session_config

    stop = [False]
    signal.signal(signal.SIGTERM, lambda *_: stop.__setitem__(0, True))
    payloads = []
    for i in ids:
        fake = StateMessage(
            id=i, role="leader", time_s=1e6, x_m=0.0, y_m=0.0, lat_deg=47.4, lon_deg=8.5, alt_m=500.0,
            gamma_rad=0.0, speed_mps=28.0, turn_rate_radps=1.4, out_neighbour=None, hops=0, root_leader=i,
            seq=2**63 - 1, nonce=secrets.randbelow(2**62) + 1,
        )  # fmt: skip
        payloads.append((f"circumnav/{swarm}/{i}/state", encode(fake)))  # a "session" of its own
        payloads.append((f"circumnav/{swarm}/{i}/state", os.urandom(90)))  # garbage
    unknown = StateMessage(
        id=99, role="leader", time_s=1.0, x_m=1.0, y_m=1.0, lat_deg=47.4, lon_deg=8.5, alt_m=500.0,
        gamma_rad=0.0, speed_mps=28.0, turn_rate_radps=1.4, out_neighbour=None, hops=0, root_leader=99, seq=1,
    )  # fmt: skip
    payloads.append((f"circumnav/{swarm}/99/state", encode(unknown)))
    limit = int(rate * seconds)
    sent = 0
    with zenoh.open(session_config(BusConfig(swarm=swarm, connect=(endpoint,)))) as session:
        pubs = [(session.declare_publisher(key), payload) for key, payload in payloads]
        print("rogue: ready", flush=True)
        sys.stdin.readline()  # "go": the bench says when the formation has settled
        t0 = time.monotonic()
        c0 = time.process_time()
        while not stop[0] and sent < limit and time.monotonic() - t0 < seconds:
            for _ in range(BATCH):
                pub, payload = pubs[sent % len(pubs)]
                pub.put(payload)
                sent += 1
            ahead = t0 + sent / rate - time.monotonic()
            if ahead > 0:
                time.sleep(ahead)
        wall = time.monotonic() - t0
        cpu = time.process_time() - c0
    print(json.dumps({"sent": sent, "seconds": wall, "rate": sent / max(wall, 1e-9), "cpu_pct": 100 * cpu / wall}))
    return 0


# -- the flights ------------------------------------------------------------------------------------


def fly(plan, seconds: float, time_scale: float, work: Path, rate: float) -> dict:
    opts = SwarmOptions(
        scenario_path=CASE1, time_scale=time_scale, duration_s=seconds, log_dir=work, roll_rate_dps=1000
    )
    attacker = None
    with Swarm(plan, opts) as swarm:
        if rate > 0:
            wall_left = seconds / time_scale + 5.0  # the bound in time (the flight ends it first)
            attacker = subprocess.Popen(
                [sys.executable, __file__, "--rogue", swarm.bus_endpoint, swarm.swarm_name, str(rate),
                 str(wall_left), *map(str, swarm.ids)],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)},
            )  # fmt: skip
            assert attacker.stdout.readline().startswith("rogue: ready")
        while swarm.flown_s() < FORMED_S:
            time.sleep(0.02)
        if attacker is not None:
            attacker.stdin.write("go\n")
            attacker.stdin.flush()
        cpu0 = {i: cpu_s(c.pid) for i, c in swarm.agents.items()}
        router0 = cpu_s(swarm.router.pid)
        w0 = time.monotonic()
        flown = swarm.run_for(seconds)
        wall = time.monotonic() - w0
        cpu = {i: 100 * (cpu_s(c.pid) - cpu0[i]) / wall for i, c in swarm.agents.items()}
        router_cpu = 100 * (cpu_s(swarm.router.pid) - router0) / wall
        rogue_report = None
        if attacker is not None:
            attacker.send_signal(signal.SIGTERM)
            out, _ = attacker.communicate(timeout=30)
            rogue_report = json.loads(out.strip().splitlines()[-1])
        name = swarm.swarm_name
    rep = summarise(plan, [work], name, "swarm-mock", flown).summary
    rows = {v["id"]: v for v in rep["vehicles"]}
    dropped: dict[str, int] = {}
    for v in rows.values():
        for k, n in v["bus_dropped"].items():
            dropped[k] = dropped.get(k, 0) + n
    return {
        "converged": rep["converged"],
        "graph": {i: v["out_neighbour"] for i, v in rows.items()},
        "radius": {i: v["radius_final"] for i, v in rows.items()},
        "deadlines_met": {i: v["deadlines_met"] for i, v in rows.items()},
        "skipped_fraction": {
            i: round(v["telemetry_gaps"] / max(1, v["telemetry_gaps"] + seconds * plan.scenario.guidance.rate_hz), 4)
            for i, v in rows.items()
        },
        "cpu_agent_pct": {i: round(c, 2) for i, c in cpu.items()},
        "cpu_router_pct": round(router_cpu, 2),
        "wall_s": round(wall, 2),
        "bus_dropped": dropped,
        "rogue": rogue_report,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rate", type=float, default=10_000.0, help="rogue puts per wall second (default 10000)")
    parser.add_argument("--seconds", type=float, default=60.0, help="vehicle seconds per flight (default 60)")
    parser.add_argument("--time-scale", type=float, default=5.0, help="time scale (default 5)")
    parser.add_argument("--keep", type=Path, metavar="DIR", help="keep the flight logs in DIR (default: a temp dir)")
    parser.add_argument("--rogue", nargs="+", help=argparse.SUPPRESS)
    parser.add_argument(
        "--mavlink",
        action="store_true",
        help="flood a signed vehicle's MAVLink sockets instead (bench/_mavlink_flood.py)",
    )
    add_common_args(parser)
    args = parser.parse_args()
    if args.rogue:
        endpoint, swarm, rate, seconds, *ids = args.rogue
        return rogue(endpoint, swarm, float(rate), float(seconds), [int(i) for i in ids])
    check_target(args.json)
    if args.mavlink:
        return mavlink_flood(args)
    seconds = 20.0 if args.quick else args.seconds
    plan = build_plan(load_scenario(CASE1))
    with tempfile.TemporaryDirectory(prefix="bench-flood-") as tmp:
        work = args.keep or Path(tmp)
        clean = fly(plan, seconds, args.time_scale, work / "clean", 0.0)
        flood = fly(plan, seconds, args.time_scale, work / "flood", args.rate)
    rogue_report = flood.pop("rogue")
    clean.pop("rogue")
    print(f"Case 1, {seconds:g} vehicle s at time scale {args.time_scale:g}; flood from t = {FORMED_S:g} s")
    print(
        f"rogue: {rogue_report['sent']} msgs in {rogue_report['seconds']:.1f} s = {rogue_report['rate']:.0f} msgs/s "
        f"({rogue_report['cpu_pct']:.0f}% of a core)"
    )
    print(
        f"{'':8}{'converged':>10} {'deadlines met (min)':>20} {'skipped (max)':>14} {'agent CPU % (median, max)':>27}"
    )
    for name, r in (("clean", clean), ("flood", flood)):
        cpu = list(r["cpu_agent_pct"].values())
        print(
            f"{name:8}{str(r['converged']):>10} {min(r['deadlines_met'].values()):>20.4f} "
            f"{max(r['skipped_fraction'].values()):>14.4f} {statistics.median(cpu):>17.1f}, {max(cpu):.1f}"
            f"   router CPU {r['cpu_router_pct']:.1f}%, {r['wall_s']:.1f} s wall"
        )
    same_graph = clean["graph"] == flood["graph"]
    same = clean["converged"] == flood["converged"] and same_graph
    print(f"graph clean {clean['graph']} flood {flood['graph']}: {'same' if same_graph else 'DIFFERENT'}")
    print(f"result (convergence and graph): {'same' if same else 'DIFFERENT'}")
    print(f"agents dropped (all), clean: {clean['bus_dropped']}")
    print(f"agents dropped (all), flood: {flood['bus_dropped']}")
    write_report(
        args.json, "flood", {"clean": clean, "flood": flood, "rogue": rogue_report, "same_result": same}, args.quick
    )
    return 0 if same else 1


def mavlink_flood(args) -> int:
    """``--mavlink``: the socket flood of ``_mavlink_flood`` (``--rate`` datagrams/s, default 2000;
    ``--seconds`` wall, default 30, 9 with ``--quick``). Exit 1 if the station lost the vehicle,
    anything was reflected beyond one frame per frame, or a table outgrew its bound."""
    from _mavlink_flood import run

    from vehicles.transport.bounds import MAX_PARSERS, MAX_UDP_DESTINATIONS

    seconds = 9.0 if args.quick else (args.seconds if args.seconds != 60.0 else 30.0)
    rate = args.rate if args.rate != 10_000.0 else 2_000.0
    r = run(rate, seconds)
    f = r["flood"]
    print(
        f"MAVLink flood: {f['flood_datagrams']} datagrams ({f['flood_bytes']} B) in {f['flood_s']:.1f} s "
        f"from 512 ports + 8 TCP tricklers, against a signed vehicle"
    )
    pos = r["positions_per_s"]
    print(f"station positions/s: before {pos['before']:.1f}, flood {pos['flood']:.1f}, after {pos['after']:.1f}")
    print(f"worst kept: {r['worst']} (caps: parsers {MAX_PARSERS}, destinations {MAX_UDP_DESTINATIONS}, tcp 8)")
    print(f"reflected to the flood's ports: {r['reflected_bytes']} B = {r['reflection_factor']:.3f} of what it sent")
    print(
        f"station still commands the vehicle: {r['station_still_commands']}; duplicate refusals {r['duplicate_system']}"
    )
    print(f"vehicle counters: {r['vehicle_counters']}")
    write_report(args.json, "flood_mavlink", r, args.quick)
    ok = (
        r["station_still_commands"]
        and pos["flood"] > 0
        and r["reflection_factor"] < 1.0
        and r["worst"]["parsers"] <= MAX_PARSERS
        and r["worst"]["udp_destinations"] <= MAX_UDP_DESTINATIONS
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
