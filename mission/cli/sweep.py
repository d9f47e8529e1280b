"""`mission sweep`: converged fraction over a grid of gains and perturbed scenes, on Dask."""

import math
import sys

import numpy as np

from mission.cli._common import Progress, check_output_file, prepare_output_dir, write_json
from mission.errors import MissionError
from mission.scenario import load_scenario


def add_parser(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="gains x perturbed scenes through the batch kernel on Dask (local cluster by default)",
        description="Perturb the scenario's start states (seeded), fly every (C1, C2, scene) through "
        "the batch kernel and report per grid cell: fraction converged (within 1% of the expected radius and rate over the last 10% of the run), median "
        "and p95 settling time, fraction certified by `mission check`'s per-edge stability, and the "
        "worst edge's max Re(lambda). Runs on an in-process Dask LocalCluster of this machine's cores, "
        "or on a real cluster with --scheduler.",
    )
    p.add_argument("scenario", help="scenario TOML file")
    p.add_argument("--c1", required=True, metavar="A:B:N", help="C1 values: N from A to B (1/s)")
    p.add_argument("--c2", required=True, metavar="A:B:N", help="C2 values: N from A to B (1/s)")
    p.add_argument("--scenes", required=True, type=int, metavar="M", help="perturbed scenes per cell")
    p.add_argument("--duration", type=float, metavar="S", help="simulated s per run (default: the scenario's)")
    p.add_argument("--dt", type=float, metavar="S", help="integration step, s (default: the scenario's)")
    p.add_argument("--seed", type=int, default=0, metavar="K", help="perturbation seed (default 0)")
    p.add_argument("--spread", type=float, default=10.0, metavar="M", help="start positions moved up to M m (10)")
    p.add_argument(
        "--heading-spread", type=float, default=180.0, metavar="DEG", help="headings turned up to DEG (180: any)"
    )
    p.add_argument("--json", metavar="PATH|-", help="write the result JSON to PATH, or stdout with '-'")
    p.add_argument("--plot", metavar="DIR", help="write the heat map (PNG) into DIR")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler (tcp://host:8786); default: local cluster")
    p.add_argument("--workers", type=int, metavar="N", help="local cluster worker processes (default: one per core)")
    p.set_defaults(func=run)


def run(args) -> int:
    from mission.sweep import SweepSettings, parse_grid, run_sweep
    from mission.sweep.cluster import dask_client

    c1, c2 = parse_grid(args.c1, "--c1"), parse_grid(args.c2, "--c2")
    if args.scenes < 1:
        raise MissionError(f"--scenes {args.scenes}: need at least 1 scene")
    if args.workers is not None and args.workers < 1:
        raise MissionError(f"--workers {args.workers}: need at least 1")
    if not (math.isfinite(args.spread) and args.spread >= 0):
        raise MissionError(f"--spread {args.spread}: need a finite distance >= 0 m")
    if not (math.isfinite(args.heading_spread) and 0 <= args.heading_spread <= 180):
        raise MissionError(f"--heading-spread {args.heading_spread}: need 0..180 degrees")
    scenario = load_scenario(args.scenario)
    duration = args.duration if args.duration is not None else scenario.sim.duration_s
    dt = args.dt if args.dt is not None else scenario.sim.dt_s
    if not (math.isfinite(duration) and math.isfinite(dt) and duration > 0 and 0 < dt <= duration):
        raise MissionError("need --duration > 0 and 0 < --dt <= duration")
    check_output_file(args.json)
    prepare_output_dir(args.plot)
    settings = SweepSettings(
        c1=tuple(float(c) for c in c1),
        c2=tuple(float(c) for c in c2),
        n_scenes=args.scenes,
        duration_s=duration,
        dt_s=dt,
        seed=args.seed,
        spread_m=args.spread,
        heading_spread_rad=math.radians(args.heading_spread),
    )
    progress = Progress(f"sweep {scenario.name} ({c1.size}x{c2.size} gains x {args.scenes} scenes)")
    with dask_client(args.scheduler, args.workers) as client:
        result = run_sweep(scenario, settings, client=client, progress=progress)
    progress.done()
    if result["scenes"]["dropped"]:
        d = result["scenes"]["dropped"]
        print(
            f"mission sweep: {len(d)} of {args.scenes} scenes dropped as unflyable under any gains "
            f"(first: scene {d[0]['scene']}: {d[0]['reason']})",
            file=sys.stderr,
        )
    if args.json:
        write_json(result, args.json)
    if args.json != "-":
        print(_table(result))
    if args.plot:
        from mission.sweep.figure import write_sweep_figure

        path = write_sweep_figure(result, args.plot, boundary=_nominal_boundary(scenario, c1, c2))
        print(f"figure: {path}", file=sys.stderr)
    return 0


def _nominal_boundary(scenario, c1, c2, points=41):
    """The unperturbed scenario's worst edge max Re(lambda) on a finer grid (for the contour)."""
    import dataclasses

    from mission.plan import build_plan
    from mission.sweep.evaluate import certificate_grid
    from mission.sweep.scenes import unflyable_reason

    sc = dataclasses.replace(scenario, guidance=dataclasses.replace(scenario.guidance, c1=1.0, c2=1.0))
    plan = build_plan(sc)
    if unflyable_reason(plan) is not None or not plan.edges():
        return None
    f1 = np.linspace(min(c1[0], 0.9), max(c1[-1], 1.1), points)
    f2 = np.linspace(min(c2[0], 1.9), max(c2[-1], 2.1), points)
    return f1, f2, certificate_grid(plan, f1, f2)


def _table(result) -> str:
    c1, c2 = result["c1"], result["c2"]
    cells = {(c["c1"], c["c2"]): c for c in result["cells"]}
    sc = result["scenes"]
    head = (
        f"{result['scenario']}: {len(c1)}x{len(c2)} gains x {sc['flown']} scenes "
        f"({sc['requested'] - sc['flown']} dropped), {result['duration']:g} s, seed {result['seed']}"
    )
    rows = [head, "converged fraction / certified fraction (rows C2, columns C1)"]
    corner = "C2 \\ C1"
    rows.append(f"{corner:>8} " + " ".join(f"{a:>11.3g}" for a in c1))
    for b in reversed(c2):
        line = []
        for a in c1:
            c = cells[(round(a, 6), round(b, 6))]
            line.append(f"{c['converged_fraction']:>5.2f}/{c['certified_fraction']:<5.2f}")
        rows.append((f"{b:>8.3g} " + " ".join(line)).rstrip())
    return "\n".join(rows)
