"""The batch kernels per core: CPU time per vehicle-step, and what the compiler made of them.

For the numba kernel and the SIMD-lanes kernel, in still air and in a steady 6 m/s wind with
light turbulence, at N = 10 000 (1 000 stacked 10-vehicle scenarios) on one numba thread:
CPU nanoseconds per vehicle-step by ``time.process_time`` over two run lengths (the setup
cancels; CPU time, so the figure stands on a loaded machine), median of --reps. Then the asm of
each kernel's tile function from a fresh compile: packed-double instructions by register width
(zmm = 8 doubles, ymm = 4), FMAs, packed divisions and square roots, scalar-double ones.

    python bench/bench_kernel.py [--reps 3] [--avx2] [--quick] [--json PATH]

``--avx2`` builds without AVX-512 (``NUMBA_CPU_NAME=znver3`` and the host's CPU features with
every ``avx512*`` turned off), to see what the wider registers buy. The timing and the asm run
in child processes on a temporary copy of the packages (cached kernels carry no asm).
``--json`` figures: ``cpu_ns`` ``{"numba"|"lanes"|"numba_wind"|"lanes_wind": ns}``, ``asm``
``{tile function: {"zmm", "ymm", "xmm", "fma", "div", "sqrt", "scalar_sd": counts}}``,
``build`` ("host" or "avx2"), ``cpu`` (LLVM's name for the host).
"""

import argparse
import collections
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _report import add_common_args, check_target, write_report

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("mission", "vehicles", "sim_bridge")  # pyproject.toml's packages
# The tile function of each kernel as NUMBA_DUMP_ASSEMBLY names it (numba_engine, lanes_engine;
# numba_wind and lanes_wind both name theirs _wind_tile: told apart by their packed divisions).
TILES = ("_integrate_tile", "_lanes_tile", "_wind_tile")
KERNELS = ("numba", "lanes", "numba_wind", "lanes_wind")


def child(n_scenarios: int, reps: int) -> None:
    """Run in the child: warm every kernel, then time each, and print one JSON line."""
    from mission.plan import build_plan
    from mission.sim.lanes_engine import integrate_lanes
    from mission.sim.montecarlo import random_plans
    from mission.sim.numba_engine import integrate_numba
    from mission.sim.problem import problem_from_plans
    from mission.sim.wind_scenes import with_wind

    dt = 0.01
    plans = random_plans(n_scenarios, 10)
    still = problem_from_plans(plans)
    scenes = [build_plan(with_wind(p.scenario, 6.0, 45.0 * k, "light", seed=k + 1)) for k, p in enumerate(plans)]
    windy = problem_from_plans(scenes)
    runs = {
        "numba": (integrate_numba, still),
        "lanes": (integrate_lanes, still),
        "numba_wind": (integrate_numba, windy),
        "lanes_wind": (integrate_lanes, windy),
    }
    for fn, p in runs.values():
        fn(p, 0.05, dt)
    samples: dict[str, list[float]] = {k: [] for k in runs}
    for _ in range(reps):
        for name, (fn, p) in runs.items():  # alternating, so a load change hits every kernel alike
            t0 = time.process_time()
            fn(p, 100 * dt, dt)
            t1 = time.process_time()
            fn(p, 300 * dt, dt)
            t2 = time.process_time()
            samples[name].append(((t2 - t1) - (t1 - t0)) / (200 * p.n) * 1e9)
    print("CPU_NS " + json.dumps({k: statistics.median(v) for k, v in samples.items()}), flush=True)


def asm_counts(dump: str) -> dict[str, dict[str, int]]:
    """Instruction counts per tile function in a NUMBA_DUMP_ASSEMBLY dump."""
    counts: dict[str, collections.Counter] = {}
    current = None
    for line in dump.splitlines():
        header = re.match(r"-+ASSEMBLY (\S+?)-+$", line)
        if header:
            name = header.group(1)
            current = None
            if name in TILES:
                key = name if name != "_wind_tile" else "_wind_tile#" + str(sum(k.startswith("_wind") for k in counts))
                current = counts.setdefault(key, collections.Counter())
            continue
        op = re.match(r"\s+(v\w+)\s+(.*)", line)
        if current is None or not op:
            continue
        mnemonic, args = op.groups()
        if mnemonic.endswith("pd"):
            current["zmm" if "zmm" in args else "ymm" if "ymm" in args else "xmm"] += 1
            current["fma"] += bool(re.match(r"vf(n?m)(add|sub)", mnemonic))
            current["div"] += mnemonic.startswith("vdivpd")
            current["sqrt"] += mnemonic.startswith("vsqrtpd")
        elif mnemonic.endswith("sd"):
            current["scalar_sd"] += 1
    out = {}
    for key, c in counts.items():
        if key.startswith("_wind_tile"):  # the lanes kernel's divides in lanes; numba_wind's does not
            key = "lanes_wind._wind_tile" if c["div"] else "numba_wind._wind_tile"
        out[key] = {k: int(c[k]) for k in ("zmm", "ymm", "xmm", "fma", "div", "sqrt", "scalar_sd")}
    return out


def avx2_env() -> dict[str, str]:
    import llvmlite.binding as ll

    features = ll.get_host_cpu_features()
    flags = ",".join(("-" if k.startswith("avx512") or not v else "+") + k for k, v in sorted(features.items()))
    return {"NUMBA_CPU_NAME": "znver3", "NUMBA_CPU_FEATURES": flags}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reps", type=int, default=3, help="timed repeats per kernel (median)")
    ap.add_argument("--avx2", action="store_true", help="build without AVX-512 (see the docstring)")
    ap.add_argument("--child", type=int, metavar="SCENARIOS", help=argparse.SUPPRESS)
    add_common_args(ap)
    args = ap.parse_args()
    if args.child:
        child(args.child, args.reps)
        return
    check_target(args.json)
    import llvmlite.binding as ll

    with tempfile.TemporaryDirectory(prefix="bench_kernel_") as tmp:
        for package in PACKAGES:  # a copy without __pycache__: a fresh compile, with its asm
            if (ROOT / package).is_dir():
                shutil.copytree(ROOT / package, Path(tmp) / package, ignore=shutil.ignore_patterns("__pycache__"))
        env = {**os.environ, "PYTHONPATH": tmp, "NUMBA_NUM_THREADS": "1", "NUMBA_DUMP_ASSEMBLY": "1"}
        if args.avx2:
            env.update(avx2_env())
        n_scenarios = 20 if args.quick else 1000
        print(f"compiling and timing in a child (N = {10 * n_scenarios}, one thread) ...", file=sys.stderr)
        cmd = [sys.executable, __file__, "--child", str(n_scenarios), "--reps", str(1 if args.quick else args.reps)]
        r = subprocess.run(cmd, env=env, cwd=tmp, capture_output=True, text=True, timeout=3600)
    if r.returncode != 0:
        sys.exit(f"bench_kernel: the child failed:\n{r.stderr[-2000:]}")
    line = next(x for x in r.stdout.splitlines() if x.startswith("CPU_NS "))
    cpu_ns = json.loads(line[len("CPU_NS ") :])
    asm = asm_counts(r.stdout)
    build = "avx2" if args.avx2 else "host"
    print(f"build {build} (host CPU {ll.get_host_cpu_name()}); CPU ns per vehicle-step, one thread:")
    for k in KERNELS:
        print(f"  {k:11s} {cpu_ns[k]:7.1f}")
    print(f"  lanes / numba: still {cpu_ns['numba'] / cpu_ns['lanes']:.2f}x, wind "
          f"{cpu_ns['numba_wind'] / cpu_ns['lanes_wind']:.2f}x")  # fmt: skip
    print("asm of the tile functions (packed-double instructions):")
    for name, c in sorted(asm.items()):
        print(f"  {name:24s} " + " ".join(f"{k} {v}" for k, v in c.items()))
    write_report(args.json, "bench_kernel", {"cpu_ns": cpu_ns, "asm": asm, "build": build,
                                             "cpu": ll.get_host_cpu_name()}, args.quick)  # fmt: skip


if __name__ == "__main__":
    main()
