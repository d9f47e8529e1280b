"""JSBSim backend speed: our inner loops vs bare JSBSim, and aircraft flown at real time.

Not a test. Prints medians (2 shared cores are noisy):

1. simulated seconds per wall second (and per CPU second) for one c172x, bare
   ``FGFDMExec.run()`` (controls frozen at trim) and ``JSBSimBackend.step()`` with our inner
   loops and 10 Hz telemetry reads, flown side by side in alternating 1 s blocks within each
   rep, and their ratio (target >= 0.85);
2. aggregate throughput of K unpaced aircraft, one process each, and from it how many
   aircraft this machine flies at real time; then a check that half that many *paced*
   aircraft (at most 8 per core) really keep up.

    python bench/bench_jsbsim.py [--reps 7] [--sim-s 60] [--paced-s 10] [--quick] [--json PATH]
    python bench/bench_jsbsim.py --gains SCENARIO [--time-scale 4] [--duration S] [--json PATH]

``--gains``: instead, fly SCENARIO's c172x swarm through the full stack twice in one session,
one swarm at a time: with the uniform pair ``mission check`` certifies (written into the
scenario as ``[guidance] c1/c2``) and with the per-follower gains ``mission check --tune
--refine --airframe jsbsim`` designs, and print each follower's ``t_converged`` side by side
(issue 26's JSBSim target: no follower settles later with the designed gains). Figures:
``gains`` ``{"uniform": [c1, c2], "designed": {id: [c1, c2]}}``, ``t_converged``
``{"uniform": {id: s}, "designed": {id: s}}`` (null: not converged), ``t_radius`` (the same,
from when the distance alone stays within 1% to the end), ``converged`` and
``deadlines_met_min`` (per arm, the fewest agent ticks met on time).

``--json`` figures: ``cpu_ratio`` and ``wall_ratio`` (our backend / bare JSBSim, medians over
the reps; ``*_ratio_best``: each side's fastest rep, the least loaded figure), ``bare_x`` /
``loops_x`` ``{"wall", "cpu"}`` (times real time),
``turning_x``, ``aggregate_sim_s_per_s`` ``{"K": ...}``, ``realtime_estimate`` and ``paced``
``{"aircraft", "kept_up", "worst_lag_ms"}`` (null with --skip-paced or --quick).
"""

import argparse
import json
import math
import multiprocessing as mp
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _report import add_common_args, check_target, write_report

from vehicles.backend import InitialState

INIT = InitialState(
    lat_deg=47.397742,
    lon_deg=8.545594,
    alt_m=588.0,
    origin_alt_m=488.0,
    yaw_rad=0.3,
    airspeed_mps=33.0,
    bank_left_limit_rad=math.radians(35.0),
    bank_right_limit_rad=math.radians(12.0),
)
CHUNK_S = 0.05  # how the endpoint steps the backend (20 Hz)
TELEMETRY_EVERY = 2  # state() every other chunk: 10 Hz streams
PACED_PER_CORE = 8
BLOCK_S = 1.0  # simulated seconds per side before the paired measurement switches sides


def bare_rate(sim_s: float, clock=time.perf_counter) -> float:
    """Sim-s per wall-s of a trimmed c172x with nothing but run() (same trim as the backend)."""
    from sim_bridge.backend import JSBSimBackend

    fdm = JSBSimBackend(INIT).fdm  # a trimmed FGFDMExec; we never call the backend's loops
    n = int(round(sim_s * 120.0))
    run = fdm.run
    t0 = clock()
    for _ in range(n):
        run()
    return sim_s / (clock() - t0)


def loops_rate(sim_s: float, bank_deg: float = -25.0, clock=time.perf_counter) -> float:
    """Sim-s per wall-s of JSBSimBackend in a turn, stepped in 50 ms chunks with telemetry reads."""
    from sim_bridge.backend import JSBSimBackend

    b = JSBSimBackend(INIT)
    b.command_bank(math.radians(bank_deg))
    chunks = int(round(sim_s / CHUNK_S))
    t0 = clock()
    for i in range(chunks):
        b.step(CHUNK_S)
        if i % TELEMETRY_EVERY == 0:
            b.state()
    return sim_s / (clock() - t0)


def paired_rates(sim_s: float, clock, block_s: float = BLOCK_S) -> tuple[float, float]:
    """``(bare, loops)`` sim-s per clock-s over ``sim_s`` each, flown side by side in alternating
    blocks of ``block_s`` (order flipped every block), so that a burst of load on this shared
    machine lands on both sides rather than on one rep of one side. Bare: a trimmed c172x with
    nothing but run(); loops: JSBSimBackend level from the same trim, 50 ms steps, 10 Hz state()."""
    from sim_bridge.backend import JSBSimBackend

    bare_run = JSBSimBackend(INIT).fdm.run  # a trimmed FGFDMExec; the backend's loops never run
    b = JSBSimBackend(INIT)
    steps = int(round(block_s * 120.0))
    chunks = int(round(block_s / CHUNK_S))

    def bare_block():
        for _ in range(steps):
            bare_run()

    def loops_block():
        for i in range(chunks):
            b.step(CHUNK_S)
            if i % TELEMETRY_EVERY == 0:
                b.state()

    spent = {bare_block: 0.0, loops_block: 0.0}
    for k in range(max(1, int(round(sim_s / block_s)))):
        for side in (bare_block, loops_block) if k % 2 == 0 else (loops_block, bare_block):
            t0 = clock()
            side()
            spent[side] += clock() - t0
    flown = max(1, int(round(sim_s / block_s))) * block_s
    return flown / spent[bare_block], flown / spent[loops_block]


def _unpaced_worker(sim_s, start, out):
    start.wait()
    out.put(loops_rate(sim_s))


def aggregate_rate(k: int, sim_s: float) -> float:
    """Sum of sim-s per wall-s over k concurrent unpaced aircraft (one process each)."""
    ctx = mp.get_context("spawn")  # no fork: the parent may hold a JSBSim instance
    start, out = ctx.Event(), ctx.Queue()
    procs = [ctx.Process(target=_unpaced_worker, args=(sim_s, start, out)) for _ in range(k)]
    for p in procs:
        p.start()
    time.sleep(0.5 + 0.2 * k)  # let the interpreters import jsbsim before the clock starts
    start.set()
    rates = [out.get(timeout=600) for _ in procs]
    for p in procs:
        p.join()
    return sum(rates)


def _paced_worker(sim_s, start, out):
    from sim_bridge.backend import JSBSimBackend
    from vehicles.clock import ScaledClock

    b = JSBSimBackend(INIT)
    b.command_bank(math.radians(-25.0))
    start.wait()
    clock = ScaledClock(1.0)  # the endpoint's own pacing clock
    worst = 0.0
    for i in range(int(round(sim_s / CHUNK_S))):
        b.step(CHUNK_S)
        if i % TELEMETRY_EVERY == 0:
            b.state()
        ahead_s = clock.wall_delay_s(b.time_s)
        if ahead_s > 0:
            time.sleep(ahead_s)
        worst = max(worst, -ahead_s)
    out.put(worst)


def paced_keeps_up(k: int, sim_s: float, max_lag_s: float = 0.1) -> tuple[bool, float]:
    """Fly k aircraft paced at real time; True if none ever fell more than ``max_lag_s`` behind."""
    ctx = mp.get_context("spawn")
    start, out = ctx.Event(), ctx.Queue()
    procs = [ctx.Process(target=_paced_worker, args=(sim_s, start, out)) for _ in range(k)]
    for p in procs:
        p.start()
    time.sleep(1.0 + 0.15 * k)
    start.set()
    lags = [out.get(timeout=600) for _ in procs]
    for p in procs:
        p.join()
    worst = max(lags)
    return worst <= max_lag_s, worst


def _mission(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mission.cli", *args], capture_output=True, text=True, check=False)


def _with_uniform_pair(scenario: Path, out: Path) -> tuple[float, float]:
    """Write ``scenario`` to ``out`` with the certified uniform pair as explicit ``[guidance]``
    c1/c2 (so no tool picks or designs gains of its own), and return the pair."""
    done = _mission("check", str(scenario), "--airframe", "jsbsim", "--json", "-")
    gains = json.loads(done.stdout)["gains"]
    pair = (float(gains["c1"]), float(gains["c2"]))
    text = scenario.read_text()
    if "\n[guidance]\n" not in text:
        sys.exit(f"bench_jsbsim: {scenario}: no [guidance] table to put the uniform pair in")
    out.write_text(text.replace("\n[guidance]\n", f"\n[guidance]\nc1 = {pair[0]!r}\nc2 = {pair[1]!r}\n", 1))
    return pair


def _fly(scenario: Path, k: float, duration: float | None, log_dir: Path) -> dict:
    """``mission swarm`` on JSBSim; its summary JSON."""
    summary = log_dir.with_suffix(".json")
    args = ["swarm", str(scenario), "--backend", "jsbsim", "--time-scale", f"{k:g}", "--log-dir", str(log_dir)]
    args += ["--json", str(summary)] + ([] if duration is None else ["--duration", f"{duration:g}"])
    done = _mission(*args)
    if not summary.exists():
        sys.exit(f"bench_jsbsim: mission swarm {scenario.name} failed: {done.stderr.strip()[-400:]}")
    out = json.loads(summary.read_text())
    for v in out["vehicles"]:
        v["t_radius"] = _radius_settle(log_dir, v["id"], v["radius_expected"])
    return out


def _radius_settle(log_dir: Path, vehicle_id: int, radius: float, band: float = 0.01) -> float | None:
    """Agent time (s) from which the logged distance to the target stays within ``band`` of
    ``radius`` to the end; None if it ends outside. ``t_converged`` also needs the turn rate
    within 1%, and on JSBSim a single late telemetry sample's rate resets that clock."""
    from mission.agent.flightlog import latest_log, read_flight_log

    _, rows, _ = read_flight_log(latest_log(log_dir, vehicle_id))
    settled = None
    for r in reversed(rows):
        if abs(math.hypot(r["x"], r["y"]) / radius - 1.0) > band:
            break
        settled = r["t"]
    return settled


def compare_gains(scenario: Path, k: float, duration: float | None) -> dict:
    """Uniform pair against designed per-follower gains on one JSBSim swarm, one after the other."""
    with tempfile.TemporaryDirectory(prefix="bench-jsbsim-gains-") as tmp:
        root = Path(tmp)
        uniform, designed = root / "uniform.toml", root / "designed.toml"
        pair = _with_uniform_pair(scenario, uniform)
        tune = _mission("check", str(scenario), "--airframe", "jsbsim", "--tune", "--refine", "--write", str(designed))
        if not designed.exists():
            sys.exit(f"bench_jsbsim: mission check --tune failed: {tune.stderr.strip()[-400:]}")
        from mission.scenario import load_scenario

        per = {v.id: list(v.gains) for v in load_scenario(designed).vehicles if v.gains is not None}
        runs = {
            arm: _fly(path, k, duration, root / arm) for arm, path in (("uniform", uniform), ("designed", designed))
        }

    def per_follower(key):
        return {arm: {v["id"]: v[key] for v in s["vehicles"] if v["role"] == "follower"} for arm, s in runs.items()}

    t, tr = per_follower("t_converged"), per_follower("t_radius")
    print(f"{scenario.name} on JSBSim at {k:g}x, same session; uniform (C1, C2) = {pair}")
    print(f"  {'follower':>8}  {'gains':>16}  {'t_converged uniform / designed':>31}  {'radius settled':>22}")
    for vid in sorted(t["uniform"]):
        g = per.get(vid)
        gains = "-" if g is None else f"({g[0]:.3g}, {g[1]:.3g})"
        conv = " / ".join(_s(t[arm][vid]) for arm in ("uniform", "designed"))
        rad = " / ".join(_s(tr[arm][vid]) for arm in ("uniform", "designed"))
        print(f"  {vid:>8}  {gains:>16}  {conv:>31}  {rad:>22}")
    converged = {arm: s["converged"] for arm, s in runs.items()}
    # a loaded machine makes agents miss ticks, which slows settling: say how many were met
    met = {arm: min(v["deadlines_met"] for v in s["vehicles"]) for arm, s in runs.items()}
    print(f"  converged: {converged}; fewest agent deadlines met: {met}")
    return {
        "gains": {"uniform": list(pair), "designed": per},
        "t_converged": t,
        "t_radius": tr,
        "converged": converged,
        "deadlines_met_min": met,
    }


def _s(t: float | None) -> str:
    return "not conv." if t is None else f"{t:.1f} s"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--sim-s", type=float, default=60.0, help="simulated seconds per single-aircraft rep")
    ap.add_argument("--paced-s", type=float, default=10.0, help="simulated (= wall) seconds of the paced check")
    ap.add_argument("--skip-paced", action="store_true")
    ap.add_argument("--gains", metavar="SCENARIO", type=Path, help="compare uniform and designed gains instead")
    ap.add_argument("--time-scale", type=float, default=4.0, help="with --gains: the swarms' time scale")
    ap.add_argument("--duration", type=float, default=None, help="with --gains: vehicle seconds per swarm")
    add_common_args(ap)
    a = ap.parse_args()
    check_target(a.json)
    if a.gains is not None:
        write_report(a.json, "bench_jsbsim_gains", compare_gains(a.gains, a.time_scale, a.duration), False)
        return
    if a.quick:
        a.reps, a.sim_s, a.skip_paced = 1, 3.0, True
    fig = {"bare_x": {}, "loops_x": {}, "aggregate_sim_s_per_s": {}, "paced": None}

    import sim_bridge.quiet  # noqa: F401  (silence before the first FGFDMExec)

    print(f"one c172x, 120 Hz JSBSim, {a.reps} interleaved reps of {a.sim_s:g} s simulated (medians):")
    # Wall-clock rates are what a user sees; the CPU-time ratio is the fair one on a shared,
    # noisy machine (another process stealing the core slows one side of a pair, not both).
    for label, clock in (("wall", time.perf_counter), ("cpu", time.process_time)):
        bare, loops, ratios = [], [], []
        for _ in range(a.reps):
            # Same flight condition on both sides (level, from the same trim): JSBSim itself costs
            # ~6 % more per step in a turn, which is not overhead of our loops.
            b_, l_ = paired_rates(a.sim_s, clock)
            bare.append(b_)
            loops.append(l_)
            ratios.append(l_ / b_)
        print(
            f"  [{label:4s}] bare JSBSim run() {statistics.median(bare):6.1f}x, JSBSimBackend (our loops) "
            f"{statistics.median(loops):6.1f}x, ratio {statistics.median(ratios):.3f} "
            f"(target >= 0.85; min {min(ratios):.3f}, max {max(ratios):.3f}); "
            f"each side's fastest rep {max(loops) / max(bare):.3f}"
        )
        fig[f"{label}_ratio"] = statistics.median(ratios)
        # Load only ever adds time, so each side's fastest rep is the closest to its own cost.
        fig[f"{label}_ratio_best"] = max(loops) / max(bare)
        fig["bare_x"][label] = statistics.median(bare)
        fig["loops_x"][label] = statistics.median(loops)

    turning = statistics.median(loops_rate(a.sim_s) for _ in range(3))
    print(f"  JSBSimBackend in a 25° turn: {turning:6.1f}x real time (wall)")
    fig["turning_x"] = turning

    cores = os.cpu_count() or 1
    agg = {}
    for k in sorted({1, cores} if a.quick else {1, cores, 2 * cores}):
        agg[k] = statistics.median(aggregate_rate(k, a.sim_s / 2) for _ in range(1 if a.quick else 3))
        print(f"  {k} unpaced aircraft (one process each): aggregate {agg[k]:7.1f} sim-s per wall-s")
        fig["aggregate_sim_s_per_s"][str(k)] = agg[k]
    estimate = int(max(agg.values()))
    fig["realtime_estimate"] = estimate
    print(f"estimate: ~{estimate} aircraft at real time on {cores} cores (aggregate throughput)")
    if a.skip_paced:
        write_report(a.json, "bench_jsbsim", fig, a.quick)
        return
    # The estimate ignores per-process overheads (memory, scheduler); check it with paced aircraft,
    # at most PACED_PER_CORE per core: at ~600x real time per aircraft the estimate runs to
    # hundreds, and spawning hundreds of interpreters on a shared box measures the box.
    k = max(1, min(int(estimate * 0.5), PACED_PER_CORE * cores))
    ok, worst = paced_keeps_up(k, a.paced_s)
    print(
        f"paced check: {k} aircraft at 1x for {a.paced_s:g} s: {'kept up' if ok else 'FELL BEHIND'} "
        f"(worst lag {worst * 1000:.0f} ms)"
    )
    fig["paced"] = {"aircraft": k, "kept_up": ok, "worst_lag_ms": worst * 1000}
    write_report(a.json, "bench_jsbsim", fig, a.quick)


if __name__ == "__main__":
    main()
