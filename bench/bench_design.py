"""How long the gain and neighbour designer takes (issue 26: under a second for 20 aircraft).

A benchmark, not a test: it prints, it asserts nothing. Scenes like the built-in's (one leader
on a 300 m orbit at 30 m/s, followers at 20-40 m/s with 30 degree bank limits, placed within
800 m of the target), N aircraft each; the uniform pair is given, so the stack's own uniform
search (mission.plan.gains) is not timed. Timed separately: `design_plan` on the nearest-connected
tree (per-edge gains only), and `build_plan` under graph = "fastest-certified" (the tree chosen by
certified decay) followed by `design_plan`.

    python bench/bench_design.py [N ...]        (default: 5 10 20)
"""

import statistics
import sys
import time

import numpy as np

from mission.plan import build_plan
from mission.plan.design import design_plan
from mission.scenario import scenario_from_dict


def scene(n: int, seed: int, graph: str):
    rng = np.random.default_rng([seed, n])
    vehicles = [{"id": 1, "role": "leader", "position": [250.0, -150.0], "course_deg": 20.0, "speed": 30.0,
                 "orbit_radius": 300.0}]  # fmt: skip
    for vid in range(2, n + 1):
        r, a = 800.0 * np.sqrt(rng.uniform()), rng.uniform(-np.pi, np.pi)
        vehicles.append({"id": vid, "role": "follower", "position": [float(r * np.cos(a)), float(r * np.sin(a))],
                         "course_deg": float(rng.uniform(0, 360)), "speed": float(rng.uniform(20, 40))})  # fmt: skip
    raw = {
        "schema": 1,
        "name": f"bench{n}",
        "world": {"target": [0.0, 0.0], "origin": {"lat": 47.0, "lon": 8.0}},
        "guidance": {"c1": 0.035, "c2": 0.15, "graph": graph},
        "defaults": {"bank_limits_deg": [30.0, 30.0]},
        "vehicle": vehicles,
    }
    return scenario_from_dict(raw, source=f"<bench {n}>")


def timed(fn, repeats=3):
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        value = fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out), value


def main(sizes):
    design_plan(build_plan(scene(5, 0, "nearest-connected")), "mock")  # warm numpy / LAPACK
    print(f"{'N':>4} {'design (s)':>11} {'tree + design (s)':>18} {'edges':>6} {'slowest decay':>14}")
    for n in sizes:
        plain = build_plan(scene(n, 0, "nearest-connected"))
        t_design, d = timed(lambda: design_plan(plain, "mock"))
        t_tree, d2 = timed(lambda: design_plan(build_plan(scene(n, 0, "fastest-certified")), "mock"))
        slowest = min((e.certificate.decay for e in d2.edges.values()), default=float("nan"))
        print(f"{n:>4} {t_design:>11.3f} {t_tree:>18.3f} {len(d.edges):>6} {slowest:>14.4f}")


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [5, 10, 20])
