"""Swarm benchmark: end-to-end latency, CPU per agent, largest swarm at 20 Hz with >= 99% deadlines.

For N in a bounded list, flies a generated N-aircraft scenario (realistic units, one leader,
`nearest-connected`, mock vehicles, real zenoh router, real processes) at time scale 1 for a few
seconds, then reads the flight logs:

- latency: wall time from aircraft j's telemetry sample (stamp t, taken in by agent j) to the
  setpoint of its in-neighbour i that used j's state with stamp t (monotonic clock, shared by
  all processes on one Linux machine); p50 / p99 over every (i, tick);
- deadlines met: due 20 Hz ticks whose setpoint left before the next telemetry sample arrived
  (a tick with no setpoint at all, "skipped", is missed too; both fractions are reported), over
  the whole flight (what ``largest_99`` is judged on), and "steady" over the measured window only,
  after the 2 s warm-up (the formation); both end when the swarm is told to stop (the ticks due
  while 50 agents shut down together, and those of them missed, are reported apart: "stopping");
- CPU per agent and per vehicle: utime + stime from /proc over the flight, as % of one core;
  the routers' together (one for the host, or one per aircraft when the swarm runs so), and the
  whole swarm's in cores;

- agent tick: wall time inside an agent from its own telemetry sample taken in to its setpoint
  sent (decode, bus, guidance, encode), p50 / p99 in µs;
- the machine over the flight (``/proc/stat``, every process on it): idle and steal, % of all
  cores. Near 0% idle the swarm is starved: its CPU figures then say what it got, not what it needs;

Usage: python bench/bench_swarm.py [--sizes 5 10 20 30 40 50] [--seconds 20] [--repeat 1]
       [--vehicles-per-process K] [--vehicle-nice N] [--rt-priority N] [--quick] [--json PATH]

``--json`` figures: ``sizes`` ``{"N": {"deadlines_met", "deadlines_met_steady", "late_fraction", "skipped_fraction", "tick_us_p50", "tick_us_p99",
"latency_p50_ms", "latency_p99_ms", "cpu_agent_pct", "cpu_vehicle_pct", "routers", "cpu_routers_pct",
"cpu_total_cores", "machine_idle_pct", "machine_steal_pct", "ticks", "stopping_ticks", "stopping_missed", "vehicle_nice",
"rt_priority"}}`` (medians of
--repeat) and ``largest_99`` (largest N with >= 99% of deadlines met, null if none).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _report import add_common_args, check_target, cpu_s, write_report

from mission.agent.flightlog import latest_log, read_flight_log
from mission.errors import MissionError
from mission.plan import build_plan
from mission.scenario import load_scenario
from mission.swarm.options import SwarmOptions, require_swarm_rt
from mission.swarm.run import Swarm


def scenario_text(n: int, seed: int = 1) -> str:
    rng = np.random.default_rng(seed)
    lines = [
        "schema = 1",
        f'name = "bench{n}"',
        "[world]",
        "target = [0.0, 0.0]",
        "origin = { lat = 47.397742, lon = 8.545594, alt = 488.0 }",
        "[guidance]",
        'graph = "nearest-connected"',
        "rate_hz = 20.0",
        "c1 = 0.035",
        "c2 = 0.07",
        "[defaults]",
        "bank_limits_deg = [35.0, 25.0]",
    ]
    for k in range(n):
        r, th = rng.uniform(200, 600), rng.uniform(0, 2 * math.pi)
        lines += [
            "[[vehicle]]",
            f"id = {k + 1}",
            f'role = "{"leader" if k == 0 else "follower"}"',
            f"position = [{r * math.cos(th):.1f}, {r * math.sin(th):.1f}]",
            f"course_deg = {rng.uniform(0, 360):.1f}",
            f"speed = {rng.uniform(25, 35):.1f}",
            f"altitude = {100 + 5 * k}",
        ]
        if k == 0:
            lines += ["orbit_radius = 300.0", 'orbit_direction = "ccw"']
    return "\n".join(lines) + "\n"


def machine_times() -> list[int]:
    """The machine's CPU time counters (all cores, clock ticks): user nice system idle iowait irq
    softirq steal, from the first line of ``/proc/stat``."""
    return [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:9]]


def idle_steal_pct(before: list[int], after: list[int]) -> tuple[float, float]:
    """Idle (idle + iowait) and steal between two ``machine_times``, % of all the cores' time."""
    d = [b - a for a, b in zip(before, after)]
    total = sum(d) or 1
    return 100.0 * (d[3] + d[4]) / total, 100.0 * d[7] / total


def prioritise(procs, nice: int) -> bool:
    """Run the vehicle processes at ``nice`` (negative: ahead of the agents). On aircraft the
    autopilot has its own processor, the agent's load never delays it; on one shared 2-core
    machine a vehicle process serving ten aircraft, held up behind fifty agents, skips a tick on
    all ten. False if not permitted (needs root or CAP_SYS_NICE).

    With the kernel's autogroups on (``/proc/sys/kernel/sched_autogroup_enabled``), every process
    ``mission swarm`` starts is in a session, and so a scheduling group, of its own, and a nice
    value only ranks threads within their group: the group's own nice (``/proc/PID/autogroup``)
    is what ranks a vehicle process against the agents, so both are set."""
    try:
        for c in procs:
            os.setpriority(os.PRIO_PROCESS, c.pid, nice)
            for tid in os.listdir(f"/proc/{c.pid}/task"):  # every thread of it
                os.setpriority(os.PRIO_PROCESS, int(tid), nice)
            if autogroups_on():
                Path(f"/proc/{c.pid}/autogroup").write_text(str(nice))
    except OSError:  # not permitted, or the process is gone
        return False
    return True


def autogroups_on() -> bool:
    try:
        return Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip() == "1"
    except OSError:
        return False


def fly(
    n: int,
    seconds: float,
    work: Path,
    per_process: int = 1,
    one_router: bool = True,
    nice: int = 0,
    rt_priority: int | None = None,
) -> dict:
    path = work / f"bench{n}.toml"
    path.write_text(scenario_text(n))
    plan = build_plan(load_scenario(path))
    log_dir = work / f"logs{n}"
    opts = SwarmOptions(
        scenario_path=path,
        time_scale=1.0,
        duration_s=seconds,
        log_dir=log_dir,
        vehicles_per_process=per_process,
        one_router=one_router,
        rt_priority=rt_priority,
    )
    with Swarm(plan, opts) as swarm:
        swarm.run_for(2.0)  # formation done, streams at rate
        agent0 = {i: cpu_s(c.pid) for i, c in swarm.agents.items()}
        procs = swarm.vehicle_processes()
        prioritised = bool(nice) and prioritise(procs, nice)
        if nice and not prioritised:
            print(f"bench_swarm: --vehicle-nice {nice} not permitted here (needs root); vehicles at nice 0",
                  file=sys.stderr)  # fmt: skip
        veh0 = [cpu_s(c.pid) for c in procs]
        routers = list(swarm.routers.values())
        router0 = [cpu_s(c.pid) for c in routers]
        w0, m0 = time.monotonic(), machine_times()
        swarm.run_for(seconds)
        w1, m1 = time.monotonic(), machine_times()
        wall = w1 - w0
        agent_cpu = [(cpu_s(c.pid) - agent0[i]) / wall for i, c in swarm.agents.items()]
        router_cpu = sum(cpu_s(c.pid) - c0 for c, c0 in zip(routers, router0)) / wall
        # per vehicle: a shared process's CPU split over the aircraft it serves
        veh_cpu = [(cpu_s(c.pid) - c0) / wall / (n / len(procs)) for c, c0 in zip(procs, veh0)]
    logs = {i: read_flight_log(latest_log(log_dir, i))[1] for i in swarm.ids}
    taken_in = {i: {r["t"]: r["wall"] for r in ticks} for i, ticks in logs.items()}
    lat, tick_s, ticks_n, late, skipped = [], [], 0, 0, 0
    steady_n = steady_missed = 0  # the same, for the ticks of the measured window (after formation)
    stop_n = stop_missed = 0  # ticks after the flight, while the swarm is being stopped: not counted
    for ticks in logs.values():
        for r in ticks:
            if r["wall"] > w1:
                # 50 agents closing their sessions and logs at once starve the ones not yet
                # stopped (measured: 50-160 skipped ticks in the last 0.3 s of an 8 s flight)
                stop_n += 1 + r["skipped"]
                stop_missed += bool(r["late"]) + r["skipped"]
                continue
            # a deadline per due tick: a tick skipped (no setpoint in its 50 ms) is missed as much as a
            # late one, whoever caused it (an agent too slow, or a vehicle process lagging)
            ticks_n += 1 + r["skipped"]
            late += bool(r["late"])
            skipped += r["skipped"]
            if r["wall"] >= w0:  # the agents' clock is this host's monotonic one
                steady_n += 1 + r["skipped"]
                steady_missed += bool(r["late"]) + r["skipped"]
            tick_s.append(r["sent"] - r["wall"])
            j, t = r["out"], r["nbr_t"]
            if j is not None and t is not None and t in taken_in.get(j, {}):
                lat.append(r["sent"] - taken_in[j][t])
    lat_ms = np.array(lat) * 1e3
    tick_us = np.array(tick_s) * 1e6
    return {
        "n": n,
        "ticks": ticks_n,
        "deadlines_met": 1.0 - (late + skipped) / max(1, ticks_n),
        # the whole flight above (formation included), up to the moment the swarm is told to stop;
        # here only from the end of the 2 s warm-up, the window the CPU figures are from
        "deadlines_met_steady": 1.0 - steady_missed / max(1, steady_n),
        "stopping_ticks": stop_n,  # due while the swarm was being stopped (left out of both above)
        "stopping_missed": stop_missed,
        "late_fraction": late / max(1, ticks_n),
        "skipped_fraction": skipped / max(1, ticks_n),
        "tick_us_p50": float(np.percentile(tick_us, 50)) if tick_s else math.nan,
        "tick_us_p99": float(np.percentile(tick_us, 99)) if tick_s else math.nan,
        "latency_p50_ms": float(np.percentile(lat_ms, 50)) if lat else math.nan,
        "latency_p99_ms": float(np.percentile(lat_ms, 99)) if lat else math.nan,
        "cpu_agent_pct": 100 * statistics.median(agent_cpu),
        "cpu_vehicle_pct": 100 * statistics.median(veh_cpu),
        "routers": len(routers),
        "cpu_routers_pct": 100 * router_cpu,  # all routers together, % of one core
        # everything the swarm ran on this machine, in cores (agents + vehicles + routers)
        "cpu_total_cores": sum(agent_cpu) + sum(veh_cpu) * (n / len(procs)) + router_cpu,
        "machine_idle_pct": idle_steal_pct(m0, m1)[0],
        "machine_steal_pct": idle_steal_pct(m0, m1)[1],
        "vehicle_nice": nice if prioritised else 0,
        "rt_priority": rt_priority,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[5, 10, 20, 30, 40, 50])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--vehicles-per-process", type=int, default=1, metavar="K", help="mock vehicles per process")
    ap.add_argument(
        "--router-per-aircraft",
        action="store_true",
        help="one router per aircraft, meshed (mission swarm's default); the bench's default is "
        "mission swarm --one-router: on one machine a mesh of 50 routers measures the routers",
    )
    ap.add_argument(
        "--vehicle-nice",
        type=int,
        default=0,
        metavar="N",
        help="run the mock vehicle processes at nice N (e.g. -5: ahead of the agents, as an "
        "autopilot on its own processor would be; needs root). Default 0: all equal",
    )
    ap.add_argument(
        "--rt-priority",
        type=int,
        metavar="N",
        help="mission swarm --rt-priority N: agents SCHED_FIFO N, vehicles above them, routers normal "
        "(needs root). Default: the normal scheduler",
    )
    add_common_args(ap)
    args = ap.parse_args(argv)
    if not -20 <= args.vehicle_nice <= 19:
        ap.error(f"--vehicle-nice must be in [-20, 19] (a nice value), got {args.vehicle_nice}")
    check_target(args.json)
    if args.rt_priority is not None:
        try:
            require_swarm_rt(args.rt_priority)  # one line now, not a traceback from the first flight
        except MissionError as exc:
            ap.error(str(exc))
    if args.quick:
        args.sizes, args.seconds, args.repeat = [3], 3.0, 1
    print(
        f"{'N':>4} {'deadl. met':>10} {'steady':>7} {'tick p50 us':>11} {'tick p99 us':>11} {'lat p50 ms':>10} {'lat p99 ms':>10} "
        f"{'CPU/agent':>9} {'CPU/veh':>8} {'routers CPU':>12} {'total':>6} {'idle':>5} {'steal':>5}  (cores: {os.cpu_count()})"
    )
    best, sizes = None, {}
    with tempfile.TemporaryDirectory(prefix="bench-swarm-") as tmp:
        for n in args.sizes:
            runs = [
                fly(
                    n,
                    args.seconds,
                    Path(tmp),
                    args.vehicles_per_process,
                    not args.router_per_aircraft,
                    args.vehicle_nice,
                    args.rt_priority,
                )
                for _ in range(max(1, args.repeat))
            ]
            med = {k: statistics.median(r[k] for r in runs) for k in runs[0] if k not in ("n", "rt_priority")}
            med["rt_priority"] = args.rt_priority
            sizes[str(n)] = med
            print(
                f"{n:>4} {100 * med['deadlines_met']:9.2f}% {100 * med['deadlines_met_steady']:6.2f}% "
                f"{med['tick_us_p50']:11.0f} {med['tick_us_p99']:11.0f} "
                f"{med['latency_p50_ms']:10.2f} {med['latency_p99_ms']:10.2f} "
                f"{med['cpu_agent_pct']:8.1f}% {med['cpu_vehicle_pct']:7.1f}% "
                f"{med['cpu_routers_pct']:6.1f}% ({med['routers']:2.0f}) {med['cpu_total_cores']:6.2f} "
                f"{med['machine_idle_pct']:4.1f}% {med['machine_steal_pct']:4.1f}%",
                flush=True,
            )
            if med["deadlines_met"] >= 0.99:
                best = n
            else:
                break  # bounded: larger swarms only do worse
    print(f"largest swarm with >= 99% of 20 Hz deadlines met: {best}")
    write_report(
        args.json,
        "bench_swarm",
        {
            "sizes": sizes,
            "largest_99": best,
            "seconds": args.seconds,
            "vehicles_per_process": args.vehicles_per_process,
            "one_router": not args.router_per_aircraft,
            "rt_priority": args.rt_priority,
        },
        args.quick,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
