"""One agent's control tick in isolation: where its CPU goes, per phase, with N - 1 peers on the bus.

Real parts end to end: a zenoh router process, a mock vehicle process (MAVLink, signed), a peer
process that plays the other N - 1 aircraft on the bus (plausible states at the control rate on
their own keys, with liveliness tokens), and in this process one follower's agent built as
``mission start`` builds it (flight log, tlog, signed link, plausibility, SwarmBus, AgentRunner).
The agent flies ``--ticks`` control ticks with a phase timer (``time.perf_counter`` around each
step of a tick, and around the link's receive thread's reading and taking in of frames) and CPU
per thread from /proc (main, the link's receive thread, the rest: zenoh's); then half as many
under cProfile (its main thread; the receive thread's profile covers its whole life), apart,
since cProfile multiplies the cost of every Python call. At time scale K the vehicle runs K
times faster, so a tick's work is the same but what happens once a wall second (the log's
fsync, heartbeats) is shared by K times more ticks. Since the link is read on the control loop's
thread while the agent flies (``MavlinkVehicleLink.inline``), the link's reading is in the main
thread's figure and its receive thread's (setup only) reads ~0; the phase timers still separate it.

``--old DIR``: also run the same measurement with the code in DIR (e.g. ``git archive`` of main)
first, side by side in one run.

Usage: python bench/bench_agent.py [--n 50] [--ticks 2000] [--time-scale 5] [--old DIR]
       [--profile-top 25] [--quick] [--json PATH]

``--json`` figures: ``{"new": R, "old": R | null}``, R = ``{"tick_us_p50", "tick_us_p99", "cpu_us_per_tick",
"cpu_us_per_tick_main", "cpu_us_per_tick_link", "cpu_us_per_tick_zenoh", "cpu_agent_pct_at_20hz",
"phases_us": {phase: mean wall us per tick}, "phases_cpu_us": {phase: mean CPU us per tick}, "tick_cpu_us",
"ticks", "missed", "peers_heard"}``.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import math
import os
import pstats
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


# -- the peer process: N - 1 other aircraft on the bus -------------------------------------------


def run_peers(args) -> int:
    """Publish plausible states of every scenario aircraft but ``own`` at ``rate`` Hz of vehicle time."""
    import zenoh

    from mission.bus import message as wire
    from mission.bus.config import BusConfig, session_config
    from mission.bus.keys import KeySpace
    from mission.scenario import load_scenario

    scenario = load_scenario(Path(args.scenario))
    keys = KeySpace(args.swarm)
    session = zenoh.open(session_config(BusConfig(swarm=args.swarm, connect=(args.bus,))))
    pubs, tokens, peers = {}, [], []
    leader = next(v.id for v in scenario.vehicles if v.is_leader)
    for v in scenario.vehicles:
        if v.id == args.own:
            continue
        pubs[v.id] = session.declare_publisher(keys.state(v.id), priority=zenoh.Priority.INTERACTIVE_HIGH)
        tokens.append(session.liveliness().declare_token(keys.alive(v.id)))
        peers.append(v)
    print("peers: ready", flush=True)
    nonce = {v.id: 1000 + v.id for v in peers}
    t0, period, seq = args.t0, 1.0 / args.rate, 0
    stop_at = time.monotonic() + args.max_wall
    try:
        while time.monotonic() < stop_at:
            seq += 1
            now = time.monotonic()
            t = max(0.0, (now - t0) * args.time_scale)  # the vehicle's clock (started at t0, same scale)
            for v in peers:
                x0, y0 = v.position_m
                lead = v.id == leader
                msg = wire.StateMessage(
                    id=v.id,
                    role=v.role,
                    time_s=t,
                    x_m=x0 + v.speed_mps * t * math.cos(v.gamma_rad),
                    y_m=y0 + v.speed_mps * t * math.sin(v.gamma_rad),
                    lat_deg=47.4,
                    lon_deg=8.5,
                    alt_m=v.altitude_m,
                    gamma_rad=v.gamma_rad,
                    speed_mps=v.speed_mps,
                    turn_rate_radps=0.0,
                    out_neighbour=None if lead else leader,
                    hops=0 if lead else 1,
                    root_leader=leader,
                    seq=seq,
                    nonce=nonce[v.id],
                )
                pubs[v.id].put(wire.encode(msg))
            # the next control period of the vehicle clock, half a period off the agent's ticks
            wake = t0 + (math.floor(t / period) + 1 + args.phase) * period / args.time_scale
            time.sleep(max(0.0, wake - time.monotonic()))
    finally:
        for tok in tokens:
            tok.undeclare()
        for p in pubs.values():
            p.undeclare()
        session.close()
    return 0


# -- the measured agent ------------------------------------------------------------------------


def _thread_cpu() -> dict[int, float]:
    """CPU seconds (user + system) of every thread of this process, by native thread id."""
    clk = os.sysconf("SC_CLK_TCK")
    out = {}
    for task in Path("/proc/self/task").iterdir():
        try:
            fields = (task / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        out[int(task.name)] = (int(fields[11]) + int(fields[12])) / clk
    return out


def run_agent(args) -> int:
    """Child mode: fly one agent (id 2, a follower) for ``--ticks`` ticks; print a JSON result line."""
    import numpy as np

    from mission.agent.core import AgentCore, params_from_plan
    from mission.agent.flightlog import FlightLog
    from mission.agent.runner import AgentRunner
    from mission.agent.tlog_link import TloggedVehicleLink, agent_tlog
    from mission.bus import BusConfig, Plausibility, SwarmBus
    from mission.bus import config as bus_config
    from mission.plan import build_plan
    from mission.scenario import load_scenario
    from mission.swarm.procs import readiness, spawn, stop_children, wait_first_line
    from mission.swarm.run import STARTUP_TIMEOUT_S, VEHICLE_READY, write_passphrase
    from vehicles.mavlink_profile import mavlink
    from vehicles.signing import read_key_file

    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    scen = Path(args.scenario)
    own = 2
    swarm = f"benchagent{os.getpid()}"
    children = []
    try:
        port = _free_port()
        bus_ep = f"tcp/127.0.0.1:{port}"
        router = spawn("router", "mission.cli.bus", ["--listen", bus_ep], work)
        children.append(router)
        wait_first_line(router, 60, r"listening on")
        keyfile = write_passphrase(work / "signing.key")
        vehicle = spawn(
            "vehicle",
            "mission.cli.vehicle",
            ["--scenario", str(scen), "--id", str(own), "--mavlink", "udpin:127.0.0.1:0",
             "--time-scale", f"{args.time_scale:g}", "--no-tlog", "--signing-key", str(keyfile)],
            work,
        )  # fmt: skip
        children.append(vehicle)
        m = readiness(vehicle, 1, VEHICLE_READY, STARTUP_TIMEOUT_S)[0]
        t0 = time.monotonic()  # the vehicle's clock started about now (no --hold-until-armed)
        url = f"udpout:{m.group(2)}:{m.group(3)}"
        peers = subprocess.Popen(
            [sys.executable, str(Path(__file__).resolve()), "--peers", "--scenario", str(scen), "--swarm", swarm,
             "--bus", bus_ep, "--own", str(own), "--t0", repr(t0), "--time-scale", f"{args.time_scale:g}",
             "--max-wall", f"{args.ticks / 20.0 / args.time_scale + 120:g}"],
            stdout=subprocess.PIPE, start_new_session=True,
        )  # fmt: skip
        try:
            if peers.stdout.readline().strip() != b"peers: ready":
                raise RuntimeError("peer process did not start")
            scenario = load_scenario(scen)
            plan = build_plan(scenario)
            params = params_from_plan(plan, own, stale_s=max(1.5, 0.25 * args.time_scale))
            spec = scenario.vehicle(own)
            log = FlightLog.create(work / "logs", own, {"id": own, "scenario": scenario.name})
            tlog = agent_tlog(log.tlog_path, own)
            key = read_key_file(keyfile)
            link = TloggedVehicleLink(url, own, scenario.world.origin, tlog=tlog, signing_key=key)
            link_prof = _profile_thread(link)
            link.connect(10.0)
            rates = {
                mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: params.rate_hz,
                mavlink.MAVLINK_MSG_ID_ATTITUDE: params.rate_hz,
                mavlink.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
            }
            plausible = Plausibility.from_scenario(scenario, clock_slack_s=max(1.0, params.stale_s))
            # zenoh's runtime as `mission start` sets it (after the helper processes were spawned,
            # so only this agent has it); code from before the setting (--old) has no such call.
            getattr(bus_config, "use_one_runtime_thread", lambda: None)()
            with SwarmBus(BusConfig(swarm=swarm, connect=(bus_ep,)), own_id=own, plausibility=plausible) as bus:
                link.prepare_guided(spec.speed_mps, spec.altitude_m, stream_rates_hz=rates)
                runner = AgentRunner(AgentCore(params), link, bus, log, spec.speed_mps)
                result = _measure(runner, args, np)
                result["peers_heard"] = len(bus.latest_all())
            link.close()
            text = io.StringIO()
            pstats.Stats(link_prof, stream=text).sort_stats("tottime").print_stats(args.profile_top)
            result["profile_link"] = text.getvalue()
            log.close()
            tlog.close()
        finally:
            peers.terminate()
            peers.wait(10)
    finally:
        stop_children(children, grace_s=3.0)
    print("RESULT " + json.dumps(result), flush=True)
    return 0


def _profile_thread(link) -> cProfile.Profile:
    """cProfile the link's receive thread over its whole life (a profiler is per thread)."""
    prof = cProfile.Profile()
    loop = link._receive_loop

    def profiled():
        prof.enable()
        try:
            loop()
        finally:
            prof.disable()

    link._receive_loop = profiled
    return prof


def _free_port() -> int:
    from mission.swarm.procs import free_tcp_port

    return free_tcp_port()


PHASES = (
    ("bus.poll", "bus", "poll"),
    ("bus.latest_all", "bus", "latest_all"),
    ("core.step", "core", "step"),
    ("link.send_bank", "link", "send_bank"),
    ("link.statustexts", "link", "statustexts_since"),
    ("bus.follow", "bus", "follow"),
    ("bus.publish_state", "bus", "publish_state"),
    ("log.tick", "log", "tick"),
    ("log.bus", "log", "bus"),
)
LINK_PHASES = (("thread: channel.receive", "channel", "receive"), ("thread: link._on_message", "link", "_on_message"))


def _measure(runner, args, np) -> dict:
    """Warm up, run ``args.ticks`` ticks with the phase timers, then half as many under cProfile."""
    stop = threading.Event()
    warm = max(20, args.ticks // 10)
    spent = {name: 0.0 for name, _, _ in PHASES + LINK_PHASES}
    spent_cpu = {name: 0.0 for name, _, _ in PHASES + LINK_PHASES}  # this thread's CPU: preemption left out
    tick_wall: list[float] = []
    tick_cpu = [0.0]
    state = {"on": False, "target": warm}
    orig_tick = runner._tick

    def timed(name, fn):
        def wrapper(*a, **kw):
            t, c = time.perf_counter(), time.thread_time()
            try:
                return fn(*a, **kw)
            finally:
                if state["on"]:
                    spent[name] += time.perf_counter() - t
                    spent_cpu[name] += time.thread_time() - c

        return wrapper

    for name, owner, attr in PHASES:
        obj = getattr(runner, owner)
        setattr(obj, attr, timed(name, getattr(obj, attr)))
    # the link's receive thread: reading + parsing frames, then taking each one in
    for name, obj, attr in LINK_PHASES:
        target = runner.link if obj == "link" else runner.link._channel
        setattr(target, attr, timed(name, getattr(target, attr)))

    def tick(*args):  # whatever the runner's tick takes (--old code may differ)
        t, c = time.perf_counter(), time.thread_time()
        orig_tick(*args)
        if state["on"]:
            tick_wall.append(time.perf_counter() - t)
            tick_cpu[0] += time.thread_time() - c
        if runner.stats.ticks >= state["target"]:
            stop.set()

    runner._tick = tick
    runner.run(stop, max_wall_s=warm / 20.0 / args.time_scale + 60)
    # measured part
    stop.clear()
    state.update(on=True, target=runner.stats.ticks + args.ticks)
    ticks0, missed0 = runner.stats.ticks, runner.stats.missed
    link_tid = runner.link._thread.native_id
    main_tid = threading.get_native_id()
    cpu0, p0 = _thread_cpu(), time.process_time()
    runner.run(stop, max_wall_s=args.ticks / 20.0 / args.time_scale * 3 + 60)
    cpu1, p1 = _thread_cpu(), time.process_time()
    n = runner.stats.ticks - ticks0
    missed = runner.stats.missed - missed0
    # then, separately (cProfile multiplies the cost of every Python call), where the time goes
    stop.clear()
    state.update(on=False, target=runner.stats.ticks + max(10, args.ticks // 2))
    prof = cProfile.Profile()
    prof.enable()
    runner.run(stop, max_wall_s=args.ticks / 20.0 / args.time_scale * 3 + 60)
    prof.disable()
    main = cpu1.get(main_tid, 0) - cpu0.get(main_tid, 0)
    link = cpu1.get(link_tid, 0) - cpu0.get(link_tid, 0)
    total = p1 - p0
    text = io.StringIO()
    pstats.Stats(prof, stream=text).sort_stats("tottime").print_stats(args.profile_top)
    us = np.array(tick_wall) * 1e6
    per = 1e6 / max(1, n)
    return {
        "ticks": n,
        "missed": missed,
        "tick_us_p50": float(np.percentile(us, 50)),
        "tick_us_p99": float(np.percentile(us, 99)),
        "cpu_us_per_tick": total * per,
        "cpu_us_per_tick_main": main * per,
        "cpu_us_per_tick_link": link * per,
        "cpu_us_per_tick_zenoh": (total - main - link) * per,
        # at 20 Hz the same work is 20 ticks a second (the fsync once a second costs the same per second)
        "cpu_agent_pct_at_20hz": 100 * total / max(1, n) * 20.0,
        "phases_us": {k: v * per for k, v in spent.items()},
        "phases_cpu_us": {k: v * per for k, v in spent_cpu.items()},
        "tick_cpu_us": tick_cpu[0] * per,
        "profile": text.getvalue(),
    }


# -- orchestration -------------------------------------------------------------------------------


def measure(code_dir: Path | None, args, work: Path, scen: Path) -> dict:
    env = dict(os.environ)
    if code_dir is not None:
        env["PYTHONPATH"] = str(code_dir)
    cmd = [sys.executable, str(Path(__file__).resolve()), "--agent", "--scenario", str(scen), "--work", str(work),
           "--ticks", str(args.ticks), "--time-scale", f"{args.time_scale:g}", "--profile-top", str(args.profile_top)]  # fmt: skip
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    for line in out.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    raise RuntimeError(f"agent measurement failed ({out.returncode}): {out.stderr.strip()[-2000:]}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=50, help="aircraft in the scenario (1 measured + N-1 peers)")
    ap.add_argument("--ticks", type=int, default=2000)
    ap.add_argument("--time-scale", type=float, default=5.0, help="vehicle clock speed (ticks per wall s = 20 K)")
    ap.add_argument("--old", type=Path, metavar="DIR", help="also measure the code in DIR (the baseline), first")
    ap.add_argument("--profile-top", type=int, default=25, help="cProfile lines to print")
    # internal modes
    ap.add_argument("--peers", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--agent", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--scenario", help=argparse.SUPPRESS)
    ap.add_argument("--work", help=argparse.SUPPRESS)
    ap.add_argument("--swarm", help=argparse.SUPPRESS)
    ap.add_argument("--bus", help=argparse.SUPPRESS)
    ap.add_argument("--own", type=int, default=2, help=argparse.SUPPRESS)
    ap.add_argument("--t0", type=float, help=argparse.SUPPRESS)
    ap.add_argument("--rate", type=float, default=20.0, help=argparse.SUPPRESS)
    ap.add_argument("--phase", type=float, default=0.5, help=argparse.SUPPRESS)
    ap.add_argument("--max-wall", type=float, default=600.0, help=argparse.SUPPRESS)
    sys.path.insert(0, str(HERE))
    from _report import add_common_args, check_target, write_report

    add_common_args(ap)
    args = ap.parse_args(argv)
    if args.peers:
        return run_peers(args)
    if args.agent:
        return run_agent(args)
    check_target(args.json)
    if args.n < 2 or args.ticks < 10 or not args.time_scale > 0:
        ap.error("--n must be >= 2, --ticks >= 10, --time-scale > 0")
    if args.old is not None and not (args.old / "mission").is_dir():
        ap.error(f"--old {args.old}: no mission/ package there")
    if args.quick:
        args.n, args.ticks, args.time_scale = 5, 100, 5.0
    from bench_swarm import scenario_text

    results = {}
    with tempfile.TemporaryDirectory(prefix="bench-agent-") as tmp:
        scen = Path(tmp) / f"bench{args.n}.toml"
        scen.write_text(scenario_text(args.n))
        sides = ([("old", args.old)] if args.old is not None else []) + [("new", None)]
        for side, code in sides:
            results[side] = measure(code, args, Path(tmp) / side, scen)
    for side, r in results.items():
        print(f"== {side}: cProfile of the agent's main thread (tottime) ==")
        print("\n".join(r.pop("profile").splitlines()[: 12 + args.profile_top]))
        print(f"== {side}: cProfile of the link's receive thread, whole run (tottime) ==")
        print("\n".join(r.pop("profile_link").splitlines()[: 12 + args.profile_top]))
    print(
        f"agent tick, N = {args.n} ({args.n - 1} peers on the bus), {args.ticks} ticks at time scale {args.time_scale:g}"
    )
    print(f"{'':28}" + "".join(f"{s:>12}" for s in results))
    rows = ["tick_us_p50", "tick_us_p99", "cpu_us_per_tick", "cpu_us_per_tick_main", "cpu_us_per_tick_link",
            "cpu_us_per_tick_zenoh", "cpu_agent_pct_at_20hz", "missed", "peers_heard"]  # fmt: skip
    for row in rows:
        print(f"{row:28}" + "".join(f"{r[row]:12.1f}" for r in results.values()))
    print(f"{'phases, us per tick':28}" + "".join(f"{s + ' wall':>12}{s + ' cpu':>12}" for s in results))
    for phase, _, _ in PHASES + LINK_PHASES:
        print(
            f"  {phase:26}"
            + "".join(f"{r['phases_us'][phase]:12.1f}{r['phases_cpu_us'][phase]:12.1f}" for r in results.values())
        )
    # The tick's CPU outside the timed phases (the runner's own code, the log record's dict), and
    # the main thread's CPU between ticks (waiting on the link: select, recvfrom, decoding).
    print(f"  {'rest of the tick':26}" + "".join(
        f"{'':12}{r['tick_cpu_us'] - sum(r['phases_cpu_us'][p] for p, _, _ in PHASES):12.1f}" for r in results.values()
    ))  # fmt: skip
    print(f"  {'main thread between ticks':26}" + "".join(
        f"{'':12}{r['cpu_us_per_tick_main'] - r['tick_cpu_us']:12.1f}" for r in results.values()
    ))  # fmt: skip
    write_report(
        args.json,
        "bench_agent",
        {"n": args.n, "ticks": args.ticks, "time_scale": args.time_scale, "new": results["new"],
         "old": results.get("old")},
        args.quick,
    )  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
